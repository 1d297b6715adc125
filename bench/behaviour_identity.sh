#!/usr/bin/env bash
# Bit-for-bit comparison of two builds' behaviour, for a refactor that must change nothing
# (docs/architecture.md, "Proving a refactor"). Both builds run the same commands; every output is
# compared with cmp:
#   - coopnav-eval JSON and replay page of the shipped team on the eight built-in mazes, and of the
#     scripted team (greedy + intervention, with and without the safety filter) on maze_05 / maze_mix;
#   - training runs: quick.json seed 1 (30 episodes, and 15 + --resume to 30), mappo.json seed 1
#     (12, and 6 + --resume to 12), smoke.json with train.trace_params at rl.threads 1 and 2
#     (param_trace.csv hashes every learner tensor after each update); for each run episodes.csv and
#     events.jsonl without their wall-clock fields, policy.safetensors, every checkpoint file and the
#     coopnav-eval --run JSON of the final team;
#   - every training config of data/configs (top level, variants/, trials/) for 3 episodes, seed 1,
#     and the shipped team on maze_05 under each evaluation patch of data/configs/eval/;
#   - with --full, the issue-18 baselines as well: quick.json seed 1 run to its pass (its curriculum
#     ends the run), 100 episodes of trial J and 50 of mappo.json.
# Usage:
#   bench/behaviour_identity.sh [--full] REFERENCE_APPS_DIR NEW_APPS_DIR [WORK_DIR]
# REF_SRC: the source tree whose data/ (configs, shipped team) the reference reads, when a change
# rewrote the config files (default: this tree; the reference's apps must have been built from
# it, since they find the shipped team in their own source tree). A run's config.json is compared
# as JSON after the new build's `coopnav-inspect migrate-config` turned the reference's flat
# intervention keys into the nested form (nulls dropped: an absent optional section is off).
# REF_ENV / NEW_ENV: extra environment for one side, e.g. NEW_ENV=COOPNAV_ISA=x86-64-v3 compares a
# build's forced-portable path with an older build (docs/performance.md, "ISA dispatch").
# KEEP_REF=1 keeps a complete earlier recording of the reference in WORK_DIR/ref instead of
# recording it again (for several comparisons against one reference).
# The two sides run at the same time (one per core). Exit status 0 when every file is identical.
# About 5 minutes on 2 cores; --full about 25.
set -euo pipefail
full=0
if [ "${1:-}" = --full ]; then full=1; shift; fi
if [ $# -lt 2 ]; then
  echo "usage: bench/behaviour_identity.sh [--full] REFERENCE_APPS_DIR NEW_APPS_DIR [WORK_DIR]" >&2
  exit 2
fi
ref="$(cd "$1" && pwd)"
new="$(cd "$2" && pwd)"
work="${3:-$(mktemp -d)}"
mkdir -p "$work"
work="$(cd "$work" && pwd)"
src="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
ref_src="$(cd "${REF_SRC:-$src}" && pwd)"
mazes="maze_01 maze_02 maze_03 maze_04 maze_05 maze_06 maze_07 maze_mix"

# record SIDE APPS SOURCE ENV...: every output of one build under $work/SIDE, with SOURCE's data/.
record() {
  local side=$1 apps=$2 tree=$3; shift 3
  local configs="$tree/data/configs"
  local out="$work/$side"
  rm -rf "$out"; mkdir -p "$out"
  local run=(env "$@")
  for m in $mazes; do
    "${run[@]}" "$apps/coopnav-eval" --policy builtin --scenario $m --episodes 4 --seed 3 \
      --json "$out/builtin-$m.json" --replay "$out/builtin-$m.html" > /dev/null
  done
  for m in maze_05 maze_mix; do
    "${run[@]}" "$apps/coopnav-eval" --policy greedy --intervention on --safety on --scenario $m \
      --episodes 4 --seed 5 --json "$out/greedy-safety-$m.json" --replay "$out/greedy-safety-$m.html" > /dev/null
    "${run[@]}" "$apps/coopnav-eval" --policy greedy --intervention on --scenario $m \
      --episodes 4 --seed 5 --json "$out/greedy-$m.json" > /dev/null
  done
  local train=("${run[@]}" "$apps/coopnav-train")
  "${train[@]}" --config "$configs/quick.json" --seed 1 --episodes 30 --out "$out/quick"
  "${train[@]}" --config "$configs/quick.json" --seed 1 --episodes 15 --out "$out/quick-resumed"
  "${train[@]}" --out "$out/quick-resumed" --resume --episodes 30
  "${train[@]}" --config "$configs/mappo.json" --seed 1 --episodes 12 --out "$out/mappo"
  "${train[@]}" --config "$configs/mappo.json" --seed 1 --episodes 6 --out "$out/mappo-resumed"
  "${train[@]}" --out "$out/mappo-resumed" --resume --episodes 12
  for threads in 1 2; do
    "${train[@]}" --config "$tree/test/data/configs/smoke_trace_t$threads.json" --episodes 3 --out "$out/smoke-t$threads"
  done
  local c name patch
  for c in "$configs"/*.json "$configs"/variants/*.json "$configs"/trials/*.json; do
    name="${c#"$configs"/}"; name="${name%.json}"; name="${name//\//-}"
    case "$name" in task|masac) continue ;; esac  # a task and an rl section, not training configs
    "${train[@]}" --config "$c" --seed 1 --episodes 3 --out "$out/config-$name" > /dev/null
  done
  for c in "$configs"/eval/*.json; do
    name="$(basename "$c" .json)"
    case "$name" in noise_*) patch=--sim ;; *) patch=--task ;; esac  # simulator patches, task patches
    "${run[@]}" "$apps/coopnav-eval" --policy builtin --scenario maze_05 --episodes 3 --seed 4 "$patch" "$c" \
      --json "$out/eval-$name.json" > /dev/null
  done
  if [ $full = 1 ]; then
    "${train[@]}" --config "$configs/quick.json" --seed 1 --out "$out/quick-to-pass"
    "${train[@]}" --config "$configs/trials/lidar_log_vertical_polyak_memory_requeue_hold.json" \
      --seed 1 --episodes 100 --out "$out/trial-j"
    "${train[@]}" --config "$configs/mappo.json" --seed 1 --episodes 50 --out "$out/mappo-50"
  fi
  for r in "$out"/*/; do
    r="${r%/}"
    [ -f "$r/policy.safetensors" ] || continue
    "${run[@]}" "$apps/coopnav-eval" --run "$r" --scenario maze_02 --episodes 3 --seed 2 \
      --json "$r.eval.json" > /dev/null
  done
  echo "full=$full" > "$out/recording-complete"
}

# A side's environment: the words of REF_ENV / NEW_ENV (none by default).
read -r -a ref_env <<< "${REF_ENV:-}"
read -r -a new_env <<< "${NEW_ENV:-}"
if [ "${KEEP_REF:-0}" = 1 ] && [ "$(cat "$work/ref/recording-complete" 2>/dev/null)" = "full=$full" ]; then
  echo "keeping the reference recording in $work/ref"
  true &
else
  record ref "$ref" "$ref_src" "${ref_env[@]}" > "$work/ref.log" 2>&1 &
fi
ref_pid=$!
record new "$new" "$src" "${new_env[@]}" > "$work/new.log" 2>&1 &
new_pid=$!
ok=1
wait $ref_pid || { echo "reference build failed: $work/ref.log" >&2; ok=0; }
wait $new_pid || { echo "new build failed: $work/new.log" >&2; ok=0; }
[ $ok = 1 ] || exit 1

status=0
compared=0
same() {  # same LABEL FILE_A FILE_B
  compared=$((compared + 1))
  if cmp -s "$2" "$3"; then return; fi
  echo "DIFFERENT: $1"
  status=1
}
# Wall-clock fields dropped; the side's directory name normalised (a resume event names its
# checkpoint's absolute path).
events() { sed -E -e 's/"seconds":[0-9.e+-]+//g' -e "s#$work/(ref|new)/#WORK/#g" "$1"; }
episodes() {  # episodes.csv without its seconds column
  awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) if ($i == "seconds") s = i }
           { line = ""; for (i = 1; i <= NF; ++i) if (i != s) line = line (line == "" ? "" : ",") $i; print line }' "$1"
}
# A config.json as canonical JSON: the reference's copy migrated by the new build first.
config_json() {  # config_json FILE [migrate]
  local tmp
  tmp="$(mktemp)"
  cp "$1" "$tmp"
  if [ "${2:-}" = migrate ]; then "$new/coopnav-inspect" migrate-config "$tmp" > /dev/null; fi
  python3 -c 'import json, sys
def clean(v):
    if isinstance(v, dict): return {k: clean(x) for k, x in v.items() if x is not None}
    if isinstance(v, list): return [clean(x) for x in v]
    return v
print(json.dumps(clean(json.load(open(sys.argv[1]))), sort_keys=True, indent=1))' "$tmp"
  rm -f "$tmp"
}
cd "$work/ref"
for f in $(find . -type f | sort); do
  label="${f#./}"
  if [ ! -f "$work/new/$f" ]; then echo "MISSING in the new build: $label"; status=1; continue; fi
  case "$f" in
    *.log) ;;
    */events.jsonl) same "$label" <(events "$f") <(events "$work/new/$f") ;;
    */episodes.csv) same "$label" <(episodes "$f") <(episodes "$work/new/$f") ;;
    */state.json) same "$label" <(events "$f") <(events "$work/new/$f") ;;
    */config.json) same "$label" <(config_json "$f" migrate) <(config_json "$work/new/$f") ;;
    *) same "$label" "$f" "$work/new/$f" ;;
  esac
done
extra=$(cd "$work/new" && find . -type f | sort | while read -r f; do [ -f "$work/ref/$f" ] || echo "${f#./}"; done)
if [ -n "$extra" ]; then echo "only in the new build: $extra"; status=1; fi
if [ $status = 0 ]; then
  echo "identical: all $compared files (reference $ref, new $new${NEW_ENV:+ with $NEW_ENV}); outputs in $work"
else
  echo "outputs in $work"
fi
exit $status
