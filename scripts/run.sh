#!/usr/bin/env bash
# One entry point for a fresh Debian 12 machine (as root) or a developer checkout:
#   bash scripts/run.sh demo   install what is missing, build the library and the three apps the
#                              demo calls, run the main job (train + evaluate, scripts/demo.sh)
#   bash scripts/run.sh test   install what is missing, build everything, run the whole test suite,
#                              the MPI experiment test (test/ci_mpi.sh), then a sanitized subset and
#                              a short fuzz run (test/ci_sanitized.sh)
#   bash scripts/run.sh build  install what is missing and build everything
# All three use one build directory with one configuration: the demo only builds fewer of its
# targets, so a later test or build run compiles just the rest and never reconfigures.
# Environment: BUILD_DIR (default build), JOBS (default nproc), COOPNAV_CMAKE_ARGS (extra cmake args),
# FUZZ_SECONDS (test mode: each libFuzzer target runs this long after the suite, default 60;
# 0 skips the sanitizer/fuzz step and its clang packages).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
# phase NAME CMD...: runs CMD and prints "[run] NAME: W s wall, C s CPU" (CPU of CMD and its
# children, user + system), so that a slow run says which part was slow and whether it waited.
TIMEFORMAT="%R %U %S"
phase() {
  local name="$1" t rc=0
  shift
  { t=$( { time "$@" 1>&3 2>&4; } 2>&1 ); } 3>&1 4>&2 || rc=$?
  [ $rc -eq 0 ] || t=$(printf '%s\n' "$t" | tail -1)
  read -r wall user sys <<<"$t"
  awk -v n="$name" -v w="$wall" -v u="$user" -v s="$sys" 'BEGIN { printf "[run] %s: %.0f s wall, %.0f s CPU\n", n, w, u + s }'
  return $rc
}
build_dir="${BUILD_DIR:-build}"
jobs="${JOBS:-$(nproc)}"
mode="${1:-build}"

# Debian packages the build needs; only the missing ones are installed.
packages=(g++ cmake ninja-build pkg-config python3 libeigen3-dev libfcl-dev libccd-dev nlohmann-json3-dev catch2 libcli11-dev)
# The Python package (python/, docs/python.md) and its pytest suite, which ctest runs.
packages+=(python3-pybind11 python3-numpy python3-pytest)
fuzz_seconds="${FUZZ_SECONDS:-60}"
# The test command's sanitizer/fuzz step needs clang and its libFuzzer/sanitizer runtimes (Debian 12: clang 14).
[ "$mode" = test ] && [ "$fuzz_seconds" != 0 ] && packages+=(clang libclang-rt-14-dev)
# The test command's replay page check (test/replay_browser_test.py) runs headless Chromium.
[ "$mode" = test ] && packages+=(chromium)
# The test command's MPI step (test/ci_mpi.sh) builds coopnav-experiment with Open MPI.
[ "$mode" = test ] && packages+=(libopenmpi-dev openmpi-bin)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
install_missing() {
  echo "[setup] installing: ${missing[*]}"
  if [ "$(id -u)" -ne 0 ]; then
    echo "[setup] need root to install packages (run as root or with sudo)" >&2
    exit 1
  fi
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
}
if [ ${#missing[@]} -gt 0 ]; then
  phase install install_missing
fi

# shellcheck disable=SC2086
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release ${COOPNAV_CMAKE_ARGS:-}
targets=()  # all
# The demo needs the library and the apps scripts/demo.sh calls: about half the build.
[ "$mode" = demo ] && targets=(--target coopnav-inspect coopnav-train coopnav-eval)
phase build cmake --build "$build_dir" -j "$jobs" "${targets[@]}"

case "$mode" in
  build) ;;
  test)
    phase ctest ctest --test-dir "$build_dir" --output-on-failure -j "$jobs"
    # coopnav-experiment under mpirun -n 2 against a one-process run of the smoke plan, built
    # with MPI beside this build (docs/experiments.md, "MPI"); about a minute.
    phase mpi bash test/ci_mpi.sh "$build_dir" "$build_dir-mpi"
    # One clang ASan + UBSan build: the core, nn, obs and env tests under the sanitizers and a
    # short libFuzzer run of each loader, one process per core (docs/reliability.md, sections 1
    # and 3). Fails on any test failure or finding.
    if [ "$fuzz_seconds" != 0 ]; then
      FUZZ_BUILD_DIR="$build_dir-fuzz" JOBS="$jobs" phase sanitized bash test/ci_sanitized.sh "$fuzz_seconds"
    fi
    ;;
  demo)
    bash scripts/demo.sh "$build_dir"
    ;;
  *)
    echo "usage: bash scripts/run.sh [build|test|demo]" >&2
    exit 2
    ;;
esac
