#!/usr/bin/env bash
# Command-line contract checks (S13): exit codes, one-line errors, JSON outputs.
set -uo pipefail
bin="$1"
src="$2"
fail=0
check() {  # check NAME EXPECTED_RC CMD...
  local name="$1" expected="$2"
  shift 2
  local out rc
  out="$("$@" 2>&1)"
  rc=$?
  if [ "$expected" = "0" ] && [ $rc -ne 0 ]; then echo "FAIL $name: exit $rc: $out"; fail=1; return; fi
  if [ "$expected" = "nonzero" ] && { [ $rc -eq 0 ] || [ $rc -ge 128 ]; }; then echo "FAIL $name: exit $rc (want 1..127): $out"; fail=1; return; fi
  echo "ok   $name"
}
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
check validate-builtin 0 "$bin/coopnav-inspect" validate maze_01 maze_02 maze_03 maze_04 maze_05 maze_06 maze_07 maze_mix
for f in "$src"/test/data/bad_scenarios/*.json; do
  case "$f" in *expected_errors.json) continue ;; esac
  check "validate-$(basename "$f")" nonzero "$bin/coopnav-inspect" validate "$f"
  lines=$("$bin/coopnav-inspect" validate "$f" 2>&1 | wc -l)
  [ "$lines" -eq 1 ] || { echo "FAIL $(basename "$f"): expected one error line, got $lines"; fail=1; }
done
check validate-missing nonzero "$bin/coopnav-inspect" validate /nonexistent.json
check render 0 "$bin/coopnav-inspect" render maze_05 -o "$tmp/m.svg"
grep -q "<svg" "$tmp/m.svg" || { echo "FAIL render: no svg"; fail=1; }
check lidar-json 0 "$bin/coopnav-inspect" lidar maze_mix --pos 5,4.2,1.8 --json
"$bin/coopnav-inspect" lidar maze_01 --json | python3 -c 'import json,sys; d=json.load(sys.stdin); assert len(d["sectors"])==8 and set(d["omega"])=={"dead","wall","narrow","open"} and len(d["position"])==3' \
  || { echo "FAIL lidar json keys"; fail=1; }
check lidar-bad-pos nonzero "$bin/coopnav-inspect" lidar maze_01 --pos 1,2
check bench-env-quick 0 "$bin/coopnav-bench" env --quick --repeats 1 --json "$tmp/b.json"
python3 -c 'import json,sys; d=json.load(open(sys.argv[1]))["env"]; assert d["team_steps_per_s"]>0 and len(d["scaling"])>=5' "$tmp/b.json" \
  || { echo "FAIL bench json"; fail=1; }
# Training smoke run, resume, and evaluation of the result (S13).
check train-smoke 0 "$bin/coopnav-train" --config "$src/test/data/configs/smoke.json" --out "$tmp/run"
for f in config.json episodes.csv events.jsonl LATEST policy.safetensors; do
  [ -f "$tmp/run/$f" ] || { echo "FAIL train-smoke: $f missing"; fail=1; }
done
check train-resume 0 "$bin/coopnav-train" --out "$tmp/run" --resume --episodes 4
check train-bad-config nonzero "$bin/coopnav-train" --config "$src/test/data/bad_scenarios/03_bad_type.json" --out "$tmp/bad"
# Malformed training configs (test/data/bad_configs): non-zero exit (no signal), exactly one
# line on stderr, nothing on stdout.
one_line_error() {  # one_line_error NAME CMD...
  local name="$1"
  shift
  local rc lines
  "$@" >"$tmp/stdout" 2>"$tmp/stderr"
  rc=$?
  lines=$(wc -l <"$tmp/stderr")
  if [ $rc -eq 0 ] || [ $rc -ge 128 ] || [ "$lines" -ne 1 ] || [ -s "$tmp/stdout" ]; then
    echo "FAIL $name: exit $rc, $lines stderr lines: $(head -c 300 "$tmp/stderr")"; fail=1
  else
    echo "ok   $name"
  fi
}
for f in "$src"/test/data/bad_configs/*.json; do
  case "$f" in *expected_errors.json) continue ;; esac
  one_line_error "train-bad-config-$(basename "$f")" "$bin/coopnav-train" --config "$f" --out "$tmp/badcfg"
  [ ! -e "$tmp/badcfg" ] || { echo "FAIL train-bad-config-$(basename "$f"): --out was created"; fail=1; rm -rf "$tmp/badcfg"; }
done
one_line_error train-missing-config "$bin/coopnav-train" --config "$tmp/no_such.json" --out "$tmp/badcfg"
# Scenario generator: a valid file, the same bytes on stdout and with -o, one-line errors.
check generate 0 "$bin/coopnav-inspect" generate --type local_optima --seed 7 -o "$tmp/gen.json"
check generate-validate 0 "$bin/coopnav-inspect" validate "$tmp/gen.json"
"$bin/coopnav-inspect" generate --type local_optima --seed 7 | cmp -s - "$tmp/gen.json" \
  || { echo "FAIL generate: stdout differs from the -o file"; fail=1; }
check generate-options 0 "$bin/coopnav-inspect" generate --type dynamic --seed 3 --size 40,24 --agents 3 --pairs 1 -o "$tmp/gen2.json"
one_line_error generate-bad-type "$bin/coopnav-inspect" generate --type maze --seed 1
one_line_error generate-too-small "$bin/coopnav-inspect" generate --type test --seed 1 --size 12,12
one_line_error generate-bad-size "$bin/coopnav-inspect" generate --type basic --seed 1 --size 30
one_line_error generate-bad-seed "$bin/coopnav-inspect" generate --type basic --seed -1
# A config referring to a scenario that does not exist (reference out of range): refused when it
# is loaded, naming the config and the pointer, before --out exists (issue 21: final_eval was
# only resolved after the whole run, having written the run directory).
printf '{"curriculum": {"stages": ["maze_01", "maze_99"]}}' >"$tmp/unknown_stage.json"
one_line_error train-unknown-stage "$bin/coopnav-train" --config "$tmp/unknown_stage.json" --out "$tmp/badstage"
grep -q "unknown_stage.json: /curriculum/stages/1: scenario 'maze_99' does not load" "$tmp/stderr" \
  || { echo "FAIL train-unknown-stage: message: $(cat "$tmp/stderr")"; fail=1; }
[ ! -e "$tmp/badstage" ] || { echo "FAIL train-unknown-stage: --out was created"; fail=1; }
printf '{"train": {"final_eval": ["no_such_maze"]}, "episodes": 1}' >"$tmp/unknown_eval.json"
one_line_error train-unknown-final-eval "$bin/coopnav-train" --config "$tmp/unknown_eval.json" --out "$tmp/badeval"
grep -q "unknown_eval.json: /train/final_eval/0: scenario 'no_such_maze' does not load" "$tmp/stderr" \
  || { echo "FAIL train-unknown-final-eval: message: $(cat "$tmp/stderr")"; fail=1; }
[ ! -e "$tmp/badeval" ] || { echo "FAIL train-unknown-final-eval: --out was created"; fail=1; }
# A run directory whose policy is a malformed safetensors file (test/data/bad_safetensors).
for f in "$src"/test/data/bad_safetensors/*.safetensors; do
  rm -rf "$tmp/badpolicy" && cp -r "$tmp/run" "$tmp/badpolicy" && cp "$f" "$tmp/badpolicy/policy.safetensors"
  one_line_error "eval-bad-policy-$(basename "$f")" "$bin/coopnav-eval" --run "$tmp/badpolicy" --scenario maze_01 --episodes 1 --seed 1
done
# A checkpoint whose learner file is malformed: --resume refuses it with one line.
latest="$(cat "$tmp/run/LATEST")"
rm -rf "$tmp/badckpt" && cp -r "$tmp/run" "$tmp/badckpt"
cp "$src/test/data/bad_safetensors/22_overlap.safetensors" "$tmp/badckpt/$latest/learner.safetensors"
one_line_error train-resume-bad-checkpoint "$bin/coopnav-train" --out "$tmp/badckpt" --resume --episodes 6
check eval-run 0 "$bin/coopnav-eval" --run "$tmp/run" --scenario maze_01 --episodes 2 --seed 1 --json "$tmp/e.json" --svg "$tmp/e.svg"
python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); need={"scenario","episodes","eta","xi","terminal_distance","arrival_gap","spl","intervention_rate","gate_weights","per_agent","ci"}; assert need <= set(d), need - set(d); assert len(d["gate_weights"])==2 and len(d["gate_weights"][0])==2' "$tmp/e.json" \
  || { echo "FAIL eval json keys"; fail=1; }
python3 -c 'import json,sys; c=json.load(open(sys.argv[1]))["ci"]; need={"eta","xi","terminal_distance","arrival_gap","spl","intervention_rate","episode_length","per_agent"}; assert need <= set(c), need - set(c); assert len(c["per_agent"])==2 and all(lo <= hi for lo, hi in [c["eta"], c["spl"]] + c["per_agent"])' "$tmp/e.json" \
  || { echo "FAIL eval json ci keys"; fail=1; }
grep -q '<svg' "$tmp/e.svg" && grep -q '>height (0..' "$tmp/e.svg" || { echo "FAIL eval svg: no drawing or no height profile"; fail=1; }
# The newest checkpoint's learner is the final policy: --checkpoint gives the same evaluation.
check eval-checkpoint 0 "$bin/coopnav-eval" --checkpoint "$tmp/run/$(cat "$tmp/run/LATEST")/learner.safetensors" --scenario maze_01 --episodes 2 --seed 1 --json "$tmp/ec.json"
python3 -c 'import json,sys; a,b=(json.load(open(f)) for f in sys.argv[1:3]); assert a["records"]==b["records"] and a["eta"]==b["eta"]' "$tmp/e.json" "$tmp/ec.json" \
  || { echo "FAIL eval --checkpoint differs from --run"; fail=1; }
check train-mappo 0 "$bin/coopnav-train" --config "$src/test/data/configs/mappo_smoke.json" --out "$tmp/mappo"
check eval-mappo 0 "$bin/coopnav-eval" --run "$tmp/mappo" --scenario maze_01 --episodes 2 --seed 1 --json "$tmp/m.json"
check eval-builtin 0 "$bin/coopnav-eval" --policy builtin --scenario maze_01 --episodes 2 --seed 1
check eval-greedy 0 "$bin/coopnav-eval" --policy greedy --scenario maze_05 --episodes 4 --seed 1
# The safety filter and the evaluation noise protocols (docs/task.md, "Safety filter"; docs/results.md).
check eval-greedy-safety 0 "$bin/coopnav-eval" --policy greedy --scenario maze_01 --episodes 2 --seed 1 --safety on \
  --sim "$src/data/configs/eval/noise_on.json" --json "$tmp/gs.json"
python3 - "$tmp/gs.json" <<'PY' || { echo "FAIL eval-greedy-safety: safety keys"; fail=1; }
import json, sys
d = json.load(open(sys.argv[1]))
assert d["safety"]["enabled"] is True and 0 <= d["safety"]["rate"] <= 1 and d["safety"]["correction"] >= 0, d["safety"]
assert len(d["records"][0]["safety_steps"]) == 2
PY
check eval-builtin-no-safety 0 "$bin/coopnav-eval" --policy builtin --scenario maze_01 --episodes 2 --seed 1 --safety off \
  --sim "$src/data/configs/eval/noise_off.json"
check rollout-safety 0 "$bin/coopnav-inspect" rollout maze_07 --policy greedy --safety on --episodes 2 --seed 1 \
  --sim "$src/data/configs/eval/noise_on.json"
echo '{"start_jitter": -1}' > "$tmp/bad_sim.json"
one_line_error eval-bad-sim "$bin/coopnav-eval" --policy greedy --scenario maze_01 --episodes 1 --sim "$tmp/bad_sim.json"
echo '{"safety": {"gamma": 0}}' > "$tmp/bad_task.json"
one_line_error rollout-bad-task "$bin/coopnav-inspect" rollout maze_01 --task "$tmp/bad_task.json" --episodes 1
check eval-no-policy nonzero "$bin/coopnav-eval" --scenario maze_05
check eval-bad-scenario nonzero "$bin/coopnav-eval" --policy random --scenario "$src/test/data/bad_scenarios/10_start_in_wall.json"
exit $fail
