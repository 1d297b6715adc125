#!/usr/bin/env bash
# One entry point for a fresh Debian 12 machine (as root) or a developer checkout:
#   bash scripts/run.sh demo   install what is missing, build, run the main job (train + evaluate demo)
#   bash scripts/run.sh test   install what is missing, build, run the whole test suite
#   bash scripts/run.sh build  install what is missing and build only
# Environment: BUILD_DIR (default build), JOBS (default nproc), COOPNAV_CMAKE_ARGS (extra cmake args).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
build_dir="${BUILD_DIR:-build}"
jobs="${JOBS:-$(nproc)}"
mode="${1:-build}"

# Debian packages the build needs; only the missing ones are installed.
packages=(g++ cmake ninja-build pkg-config python3 libeigen3-dev libfcl-dev libccd-dev nlohmann-json3-dev catch2 libcli11-dev)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "[setup] installing: ${missing[*]}"
  if [ "$(id -u)" -ne 0 ]; then
    echo "[setup] need root to install packages (run as root or with sudo)" >&2
    exit 1
  fi
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# shellcheck disable=SC2086
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release ${COOPNAV_CMAKE_ARGS:-}
cmake --build "$build_dir" -j "$jobs"

case "$mode" in
  build) ;;
  test)
    ctest --test-dir "$build_dir" --output-on-failure -j "$jobs"
    ;;
  demo)
    bash scripts/demo.sh "$build_dir"
    ;;
  *)
    echo "usage: bash scripts/run.sh [build|test|demo]" >&2
    exit 2
    ;;
esac
