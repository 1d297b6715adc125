#!/usr/bin/env bash
# Configures the clang ASan + UBSan build with the libFuzzer targets (library instrumented too),
# the one build that test/fuzz/run_fuzzers.sh and test/ci_sanitized.sh share.
#   test/fuzz/configure.sh BUILD_DIR [TESTS=OFF]    TESTS=ON also defines the unit test programs
set -euo pipefail
build="$1"
tests="${2:-OFF}"
cmake -S "$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)" -B "$build" -G Ninja -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCOOPNAV_FUZZ=ON -DCOOPNAV_SANITIZE=address,undefined \
  -DCOOPNAV_BUILD_TESTS="$tests" -DCOOPNAV_BUILD_APPS=OFF -DCOOPNAV_BUILD_EXAMPLES=OFF >/dev/null
