#!/usr/bin/env bash
# coopnav-experiment under mpirun -n 2 on data/experiments/smoke.json: rank r runs the cells
# i % 2 == r in its own process, rank 0 aggregates all six; then the same binary outside mpirun
# (one worker process at a time) runs the same plan, and every output must be identical, timing
# fields aside: results.json, tables.md, the figures, each cell's result.json, trained
# parameters and per-episode log. Open MPI's mpirun (Debian openmpi-bin).
# Usage: experiment_mpi_test.sh DIR_WITH_COOPNAV_EXPERIMENT SOURCE_DIR [MPIEXEC]
# Run by test/ci_mpi.sh (the test command) and, in a -DCOOPNAV_MPI=ON build, as cli:experiment_mpi.
set -uo pipefail
bin="$1"
src="$2"
mpiexec="${3:-mpirun}"
plan="$src/data/experiments/smoke.json"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
start=$SECONDS
pass=0 fail=0
check() {  # check NAME COMMAND...: one counted check
  local name="$1"
  shift
  if "$@"; then pass=$((pass + 1)); else echo "FAIL: $name"; fail=$((fail + 1)); fi
}
# As root (containers, CI) Open MPI refuses to start without --allow-run-as-root; --oversubscribe
# lets 2 ranks start where fewer slots are detected. Shared memory only (self,vader: one
# machine, no network probing) and no single-copy mechanism (cross-memory attach needs ptrace,
# which containers often forbid; the ranks exchange one integer).
export OMPI_MCA_btl=self,vader OMPI_MCA_btl_vader_single_copy_mechanism=none
ran_mpi() {
  timeout 300 "$mpiexec" -n 2 --oversubscribe --allow-run-as-root "$bin/coopnav-experiment" --plan "$plan" \
    --out "$tmp/mpi" >"$tmp/out" 2>"$tmp/err" || { echo "mpirun: $(tail -n 5 "$tmp/err")"; return 1; }
}
check "mpirun -n 2 exits 0" ran_mpi
cat "$tmp/out"
[ -s "$tmp/err" ] && { echo "stderr of the MPI run:"; cat "$tmp/err"; }
check "MPI banner" grep -q "6 cells, 0 already finished, 6 to run on 2 MPI rank(s)" "$tmp/out"
# Rank r ran exactly the cells i with i % 2 == r (cells are variant-major: full/1 full/2 mappo/1 ...).
cells_by_rank() {
  local cell
  for cell in full/seed-1:0 full/seed-2:1 mappo/seed-1:0 mappo/seed-2:1 greedy/seed-1:0 greedy/seed-2:1; do
    grep -q "rank ${cell#*:}: cell cells/${cell%:*}: done" "$tmp/out" || { echo "cells/${cell%:*} not done by rank ${cell#*:}"; return 1; }
  done
}
check "each rank ran its cells" cells_by_rank
check "results.json has all six cells" python3 -c '
import json, sys
d = json.load(open(sys.argv[1]))
assert len(d["cells"]) == 6 and d["missing_cells"] == [], d["missing_cells"]' "$tmp/mpi/results.json"

# The reference: the same plan without MPI, one worker process at a time.
ran_one() {
  timeout 300 "$bin/coopnav-experiment" --plan "$plan" --out "$tmp/one" --jobs 1 >"$tmp/one.out" 2>&1 ||
    { echo "one-process run: $(tail -n 5 "$tmp/one.out")"; return 1; }
}
check "one-process run exits 0" ran_one
check "outputs identical to the one-process run" python3 - "$tmp/mpi" "$tmp/one" <<'PY'
import csv, json, pathlib, sys
mpi, one = map(pathlib.Path, sys.argv[1:3])
def no_time(x):  # wall-clock fields ("seconds") differ between any two runs
    if isinstance(x, dict): return {k: no_time(v) for k, v in x.items() if k != "seconds"}
    if isinstance(x, list): return [no_time(v) for v in x]
    return x
def rows(p): return [{k: v for k, v in r.items() if k != "seconds"} for r in csv.DictReader(open(p))]
files = sorted(p.relative_to(mpi) for p in mpi.rglob("*") if p.is_file())
assert files == sorted(p.relative_to(one) for p in one.rglob("*") if p.is_file()), "different file lists"
compared, bad = 0, []
for rel in files:
    a, b = mpi / rel, one / rel
    if rel.name == "log.txt":
        continue  # progress lines with wall-clock rates; their content is in episodes.csv and result.json
    if rel.suffix == ".json":
        same = no_time(json.loads(a.read_text())) == no_time(json.loads(b.read_text()))
    elif rel.suffix == ".jsonl":
        same = [no_time(json.loads(l)) for l in a.open()] == [no_time(json.loads(l)) for l in b.open()]
    elif rel.suffix == ".csv":
        same = rows(a) == rows(b)
    else:  # tables.md, figures, trained parameters, checkpoints: byte for byte
        same = a.read_bytes() == b.read_bytes()
    compared += 1
    if not same: bad.append(str(rel))
assert not bad, f"differ: {bad}"
print(f"identical: {compared} files of the MPI run and the one-process run (timing fields aside)")
PY
echo "experiment_mpi: $pass passed, $fail failed ($((SECONDS - start)) s)"
[ "$fail" = 0 ]
