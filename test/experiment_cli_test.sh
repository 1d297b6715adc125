#!/usr/bin/env bash
# coopnav-experiment on data/experiments/smoke.json: bad plans (one line, non-zero exit), a full
# run with 2 worker processes, the outputs, a resume that reruns only the half-written cell,
# --aggregate-only and a changed plan over the same directory. (A failing worker that does not
# stop the others, and signal forwarding: test/experiment/runner_test.cpp.)
set -uo pipefail
bin="$1"
src="$2"
exe="$bin/coopnav-experiment"
fail=0
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
one_line_error() {  # one_line_error NAME EXPECTED_SUBSTRING CMD...
  local name="$1" want="$2"
  shift 2
  "$@" >"$tmp/stdout" 2>"$tmp/stderr"
  local rc=$? lines
  lines=$(wc -l <"$tmp/stderr")
  if [ $rc -eq 0 ] || [ $rc -ge 128 ] || [ "$lines" -ne 1 ] || ! grep -qF -- "$want" "$tmp/stderr"; then
    echo "FAIL $name: exit $rc, $lines stderr lines: $(head -c 400 "$tmp/stderr")"; fail=1
  else
    echo "ok   $name: $(cat "$tmp/stderr")"
  fi
}
one_line_error missing-plan "no_such_plan.json" "$exe" --plan "$tmp/no_such_plan.json" --out "$tmp/x"
printf '{"seeds": [1], "episodes": 2, "train_scenarios": ["maze_01"], "eval": {"scenarios": ["maze_01"]}, "variants": [{"name": "g", "scripted": "astar"}]}' >"$tmp/bad_scripted.json"
one_line_error bad-scripted "$tmp/bad_scripted.json: /variants/0/scripted: expected one of random, greedy, greedy+intervention, greedy+intervention+safety, got \"astar\"" "$exe" --plan "$tmp/bad_scripted.json" --out "$tmp/x"
printf '{"seeds": [1], "episodes": 2, "train_scenarios": ["maze_01"], "eval": {"scenarios": ["maze_01"]}, "variants": [{"name": "f", "config": "%s/data/configs/paper.json", "overrides": {"rl": {"hidden": "big"}}}]}' "$src" >"$tmp/bad_override.json"
one_line_error bad-override "variant 'f'" "$exe" --plan "$tmp/bad_override.json" --out "$tmp/x"
printf '{"seeds": [1], "episodes": 2, "train_scenarios": ["maze_01"], "eval": {"scenarios": ["maze_01"]}, "variants": [{"name": "f", "config": "%s/data/configs/paper.json"}], "seed": 3}' "$src" >"$tmp/unknown_key.json"
one_line_error unknown-key "/seed: unknown key" "$exe" --plan "$tmp/unknown_key.json" --out "$tmp/x"
# Command-line syntax errors are CLI11's (its message plus a --help hint), as for the other tools.
"$exe" --plan "$src/data/experiments/smoke.json" --out "$tmp/x" --jobs 0 >/dev/null 2>"$tmp/stderr"
rc=$?
if [ $rc -eq 0 ] || [ $rc -ge 128 ] || ! grep -q -- "--jobs: Value 0 not in range" "$tmp/stderr"; then
  echo "FAIL bad-jobs: exit $rc: $(cat "$tmp/stderr")"; fail=1
else
  echo "ok   bad-jobs"
fi
[ ! -e "$tmp/x" ] || { echo "FAIL bad plans created the output directory"; fail=1; }

# The smoke plan end to end.
out="$tmp/smoke"
start=$(date +%s)
if ! "$exe" --plan "$src/data/experiments/smoke.json" --out "$out" --jobs 2 >"$tmp/run.out" 2>"$tmp/run.err"; then
  echo "FAIL smoke run: $(tail -n 5 "$tmp/run.err")"; fail=1
fi
echo "ok   smoke run: $(( $(date +%s) - start )) s: $(tail -n 1 "$tmp/run.out")"
for f in plan.json results.json tables.md figures/eta_vs_episode.svg figures/xi_vs_episode.svg \
         figures/trajectory_full_maze_mix.svg figures/trajectory_mappo_maze_mix.svg figures/trajectory_greedy_maze_mix.svg \
         figures/gate_weights_full_maze_mix.svg; do
  [ -s "$out/$f" ] || { echo "FAIL smoke: $f missing"; fail=1; }
done
for v in full mappo greedy; do
  for s in 1 2; do
    for f in DONE result.json spec.json log.txt maze_01.svg maze_mix.svg; do
      [ -f "$out/cells/$v/seed-$s/$f" ] || { echo "FAIL smoke: cells/$v/seed-$s/$f missing"; fail=1; }
    done
  done
done
python3 - "$out/results.json" <<'PY' || { echo "FAIL results.json content"; fail=1; }
import json, sys
d = json.load(open(sys.argv[1]))
assert len(d["cells"]) == 6 and d["missing_cells"] == [], (len(d["cells"]), d["missing_cells"])
rows = {(p["variant"], p["scenario"]): p for p in d["pooled"]}
assert len(rows) == 6
for key in ["eta", "eta_ci", "xi", "xi_ci", "terminal_distance", "spl", "arrival_gap", "intervention_rate", "gate_weights"]:
    assert key in rows[("full", "maze_mix")], key
assert rows[("full", "maze_mix")]["seeds"] == 2 and rows[("full", "maze_mix")]["episodes"] == 4
assert len(rows[("full", "maze_mix")]["gate_weights"]) == 2
assert rows[("mappo", "maze_01")]["gate_weights"] == []
PY
grep -q "| maze_mix | Unseen (test) |" "$out/tables.md" || { echo "FAIL tables.md: no evaluation table row"; fail=1; }
grep -q "| maze_mix | MAPPO |" "$out/tables.md" || { echo "FAIL tables.md: no comparison row"; fail=1; }
grep -q "0.750" "$out/tables.md" || { echo "FAIL tables.md: no paper values"; fail=1; }
grep -q "<polyline" "$out/figures/eta_vs_episode.svg" || { echo "FAIL eta figure has no curve"; fail=1; }

# Resume: a half-written cell (no DONE, torn result) is the only one that runs again.
rm "$out/cells/mappo/seed-2/DONE"
printf '{"variant": ' >"$out/cells/mappo/seed-2/result.json"
before="$(stat -c %Y "$out/cells/full/seed-1/result.json")"
sleep 1
if ! "$exe" --plan "$src/data/experiments/smoke.json" --out "$out" --jobs 2 >"$tmp/resume.out" 2>"$tmp/resume.err"; then
  echo "FAIL resume run: $(tail -n 5 "$tmp/resume.err")"; fail=1
fi
grep -q "6 cells, 5 already finished, 1 to run" "$tmp/resume.out" || { echo "FAIL resume: $(head -n 1 "$tmp/resume.out")"; fail=1; }
grep -q "cell cells/mappo/seed-2: done" "$tmp/resume.out" || { echo "FAIL resume: mappo/seed-2 not rerun"; fail=1; }
[ "$(stat -c %Y "$out/cells/full/seed-1/result.json")" = "$before" ] || { echo "FAIL resume: a finished cell was rerun"; fail=1; }
[ -f "$out/cells/mappo/seed-2/DONE" ] || { echo "FAIL resume: no DONE"; fail=1; }
echo "ok   resume: $(head -n 1 "$tmp/resume.out")"

# --variants: only the chosen variants' cells run; the others are reported missing.
one_line_error unknown-variant "has no variant \"nope\" (it has full, mappo, greedy)" \
  "$exe" --plan "$src/data/experiments/smoke.json" --out "$tmp/only" --variants greedy,nope
if ! "$exe" --plan "$src/data/experiments/smoke.json" --out "$tmp/only" --variants greedy >"$tmp/only.out" 2>"$tmp/only.err"; then
  echo "FAIL variants run: $(tail -n 5 "$tmp/only.err")"; fail=1
fi
grep -q "2 cells of the chosen variants, 0 already finished, 2 to run" "$tmp/only.out" \
  || { echo "FAIL variants: $(head -n 1 "$tmp/only.out")"; fail=1; }
[ -f "$tmp/only/cells/greedy/seed-2/DONE" ] && [ ! -e "$tmp/only/cells/full" ] \
  || { echo "FAIL variants: wrong cells ran: $(ls "$tmp/only/cells")"; fail=1; }
python3 -c "import json,sys; d=json.load(open(sys.argv[1])); assert len(d['cells']) == 2 and len(d['missing_cells']) == 4, d['missing_cells']" \
  "$tmp/only/results.json" || { echo "FAIL variants: results.json"; fail=1; }
echo "ok   variants: $(head -n 1 "$tmp/only.out")"

# Aggregation alone, and a changed plan over the same directory is refused.
rm "$out/tables.md"
"$exe" --plan "$src/data/experiments/smoke.json" --out "$out" --aggregate-only >"$tmp/agg.out" 2>&1 && [ -s "$out/tables.md" ] \
  || { echo "FAIL aggregate-only: $(cat "$tmp/agg.out")"; fail=1; }
sed 's/"episodes": 2}/"episodes": 3}/' "$src/data/experiments/smoke.json" >"$tmp/changed.json"
sed -i "s#\"\\.\\./configs/#\"$src/data/configs/#g" "$tmp/changed.json"
one_line_error changed-plan "different plan" "$exe" --plan "$tmp/changed.json" --out "$out"

exit $fail
