"""Paths for the Python package's tests. CTest (test/scripts.cmake) sets COOPNAV_BUILD_DIR,
COOPNAV_SOURCE_DIR and PYTHONPATH=BUILD/python; run by hand:
    PYTHONPATH=build/python python3 -m pytest -q test/python
"""
import os

import pytest

SOURCE_DIR = os.environ.get("COOPNAV_SOURCE_DIR", os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..")))
BUILD_DIR = os.environ.get("COOPNAV_BUILD_DIR", os.path.join(SOURCE_DIR, "build"))


@pytest.fixture
def build_dir():
    return BUILD_DIR


@pytest.fixture
def source_dir():
    return SOURCE_DIR


def tool(name):
    """A built executable: apps/NAME or python/NAME under the build directory (skip if absent)."""
    for sub in ("apps", "python"):
        path = os.path.join(BUILD_DIR, sub, name)
        if os.path.exists(path):
            return path
    pytest.skip(f"{name} is not built in {BUILD_DIR}")
