#!/usr/bin/env bash
# coopnav-experiment under mpirun -n 2 on data/experiments/smoke.json: rank r runs the cells
# i % 2 == r in its own process, rank 0 aggregates all six. (Registered only with COOPNAV_MPI.)
set -uo pipefail
bin="$1"
src="$2"
mpiexec="${3:-mpirun}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
fail=0
if ! "$mpiexec" -n 2 --oversubscribe --allow-run-as-root "$bin/coopnav-experiment" --plan "$src/data/experiments/smoke.json" \
    --out "$tmp/mpi" >"$tmp/out" 2>"$tmp/err"; then
  echo "FAIL mpirun: $(tail -n 5 "$tmp/err")"; fail=1
fi
cat "$tmp/out"
grep -q "6 cells, 0 already finished, 6 to run on 2 MPI rank(s)" "$tmp/out" || { echo "FAIL: no MPI banner"; fail=1; }
for r in 0 1; do
  grep -q "rank $r: cell" "$tmp/out" || { echo "FAIL: rank $r ran no cell"; fail=1; }
done
python3 - "$tmp/mpi/results.json" <<'PY' || { echo "FAIL results.json"; fail=1; }
import json, sys
d = json.load(open(sys.argv[1]))
assert len(d["cells"]) == 6 and d["missing_cells"] == [], d["missing_cells"]
PY
# Rank r ran exactly the cells i with i % 2 == r (cells are variant-major: full/1 full/2 mappo/1 ...).
for cell in full/seed-1:0 full/seed-2:1 mappo/seed-1:0 mappo/seed-2:1 greedy/seed-1:0 greedy/seed-2:1; do
  grep -q "rank ${cell#*:}: cell cells/${cell%:*}: done" "$tmp/out" || { echo "FAIL: cells/${cell%:*} not done by rank ${cell#*:}"; fail=1; }
done
[ -s "$tmp/mpi/tables.md" ] || { echo "FAIL: no tables.md"; fail=1; }
exit $fail
