#!/usr/bin/env bash
# The test command's MPI step: coopnav-experiment built with MPI (test/mpi/CMakeLists.txt, one
# file compiled against BUILD_DIR installed into MPI_BUILD_DIR/prefix, so the main build stays
# without MPI), then test/experiment_mpi_test.sh: two ranks share the smoke plan and their
# outputs equal a one-process run's. Needs Open MPI (Debian libopenmpi-dev openmpi-bin).
# Usage: ci_mpi.sh BUILD_DIR MPI_BUILD_DIR   (BUILD_DIR fully built: cmake --install needs every target)
set -euo pipefail
src="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="$1"
mpi_dir="$2"
start=$SECONDS
rm -rf "$mpi_dir/prefix"
cmake --install "$build_dir" --prefix "$mpi_dir/prefix" >/dev/null
cmake -S "$src/test/mpi" -B "$mpi_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$(cd "$mpi_dir" && pwd)/prefix" >/dev/null
cmake --build "$mpi_dir"
echo "[mpi] built $mpi_dir/coopnav-experiment in $((SECONDS - start)) s"
bash "$src/test/experiment_mpi_test.sh" "$mpi_dir" "$src" "$(command -v mpirun)"
