"""`cmake --install` puts the package where python3 imports it (docs/python.md, "Install")."""
import os
import subprocess
import sys

import pytest

from conftest import BUILD_DIR


def test_installed_package_imports_and_loads_the_shipped_team(tmp_path):
    if not os.path.exists(os.path.join(BUILD_DIR, "CMakeCache.txt")):
        pytest.skip(f"no CMake build in {BUILD_DIR}")
    subprocess.run(["cmake", "--install", BUILD_DIR, "--prefix", str(tmp_path), "--component", "python"], check=True,
                   capture_output=True)
    site = tmp_path / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}" / "dist-packages"
    assert (site / "coopnav" / "__init__.py").exists()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(site)
    code = ("import coopnav; p = coopnav.Policy.load('builtin'); e = p.make_env('maze_01'); e.reset(); "
            "print(coopnav.__file__, p.num_agents)")
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True, env=env,
                         cwd=str(tmp_path)).stdout
    assert out.startswith(str(site)) and out.strip().endswith(" 2")
