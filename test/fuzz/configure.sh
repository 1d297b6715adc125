#!/usr/bin/env bash
# Configures the clang ASan + UBSan build with the libFuzzer targets (library instrumented too),
# the one build that test/fuzz/run_fuzzers.sh and test/ci_sanitized.sh share. Line tables only
# (-gline-tables-only instead of -g: the sanitizer and libFuzzer reports keep file:line in every
# frame, the compile is 12-20 % shorter), and without the experiment module, which none of its
# programs links (about a tenth of the library's compile).
#   test/fuzz/configure.sh BUILD_DIR [TESTS=OFF]    TESTS=ON also defines the unit test programs
set -euo pipefail
build="$1"
tests="${2:-OFF}"
cmake -S "$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)" -B "$build" -G Ninja -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -gline-tables-only -DNDEBUG" \
  -DCOOPNAV_EXCLUDE_MODULES=experiment -DCOOPNAV_FUZZ=ON -DCOOPNAV_SANITIZE=address,undefined \
  -DCOOPNAV_BUILD_TESTS="$tests" -DCOOPNAV_BUILD_APPS=OFF -DCOOPNAV_BUILD_EXAMPLES=OFF >/dev/null
