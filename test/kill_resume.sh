#!/usr/bin/env bash
# SIGKILL harness: starts coopnav-train on test/data/configs/kill_resume.json with a large episode
# budget, kills it with SIGKILL at a random moment, then N times: "coopnav-train --resume",
# SIGKILL at a random moment. After every kill it checks that
#   - LATEST names a complete checkpoint (state.json, learner.safetensors, buffers.safetensors),
#   - the newest checkpoint never goes backwards,
#   - every resume that got as far as logging loaded the checkpoint LATEST named when it started;
# and at the end that a resume with a finite budget runs to completion (exit 0) and that
# episodes.csv numbers its rows 1..K without gaps or duplicates. Then SIGINT and SIGTERM: a clean
# stop (exit 0, checkpoint at the last completed episode, policy written) that resumes.
#   test/kill_resume.sh BIN_DIR SOURCE_DIR [N=5] [MAX_DELAY_S=4]
set -uo pipefail
bin="$1"
src="$2"
n="${3:-5}"
max_delay="${4:-4}"
budget=100000
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
run="$tmp/run"
fail=0
kills=0
resumes_logged=0
last_episode=-1
RANDOM=${KILL_RESUME_SEED:-12345}

delay() {  # a random delay in [0.05, max_delay] seconds
  python3 -c "import random,sys; random.seed(int(sys.argv[1])); print(round(random.uniform(0.05, float(sys.argv[2])), 3))" "$RANDOM" "$max_delay"
}
resume_events() {  # grep -c prints 0 itself (and exits 1) when nothing matches
  if [ -f "$run/events.jsonl" ]; then grep -c '"event":"resume"' "$run/events.jsonl" || true; else echo 0; fi
}

start_and_kill() {  # start_and_kill ARGS... ; runs coopnav-train, SIGKILLs it after a random delay
  local d
  d=$(delay)
  "$bin/coopnav-train" "$@" >"$tmp/out" 2>"$tmp/err" &
  local pid=$!
  sleep "$d"
  if kill -0 "$pid" 2>/dev/null; then
    kill -KILL "$pid" 2>/dev/null
    kills=$((kills + 1))
  fi
  wait "$pid" 2>/dev/null
  local rc=$?
  # Killed (137) or still starting is fine; any other non-zero exit is a failure.
  if [ $rc -ne 0 ] && [ $rc -ne 137 ]; then
    echo "FAIL: coopnav-train $* exited $rc: $(tail -n 3 "$tmp/err")"
    fail=1
  fi
}

check_state() {  # check_state ITERATION
  [ -f "$run/LATEST" ] || return 0  # killed before the first checkpoint
  local latest
  latest="$(cat "$run/LATEST")"
  for f in state.json learner.safetensors buffers.safetensors; do
    [ -f "$run/$latest/$f" ] || { echo "FAIL iteration $1: $latest/$f missing"; fail=1; }
  done
  local ep="${latest#checkpoint-}"
  ep="${ep%%_*}"  # a second save at the same episode is checkpoint-<episode>_<k>
  ep=$((10#$ep))
  if [ "$ep" -lt "$last_episode" ]; then echo "FAIL iteration $1: checkpoint went back from $last_episode to $ep"; fail=1; fi
  last_episode=$ep
}

start_and_kill --config "$src/test/data/configs/kill_resume.json" --out "$run" --episodes "$budget"
check_state 0
for ((i = 1; i <= n; i++)); do
  if [ ! -f "$run/config.json" ] || [ ! -f "$run/LATEST" ]; then
    # Nothing to resume yet: start afresh into the same directory.
    rm -rf "$run"
    start_and_kill --config "$src/test/data/configs/kill_resume.json" --out "$run" --episodes "$budget"
    check_state "$i"
    continue
  fi
  expected="$(cat "$run/LATEST")"
  before=$(resume_events)
  start_and_kill --out "$run" --resume --episodes "$budget"
  after=$(resume_events)
  if [ "$after" -gt "$before" ]; then
    resumes_logged=$((resumes_logged + 1))
    got="$(grep '"event":"resume"' "$run/events.jsonl" | tail -n 1 | python3 -c 'import json,sys; print(json.loads(sys.stdin.read())["checkpoint"])')"
    case "$got" in
      *"$expected") ;;
      *) echo "FAIL iteration $i: resumed from $got, LATEST was $expected"; fail=1 ;;
    esac
  fi
  check_state "$i"
done

# Finish: a finite budget two episodes past the newest checkpoint must complete.
if [ -f "$run/LATEST" ]; then
  final=$((last_episode + 2))
  if ! "$bin/coopnav-train" --out "$run" --resume --episodes "$final" >"$tmp/out" 2>"$tmp/err"; then
    echo "FAIL final resume: $(tail -n 3 "$tmp/err")"
    fail=1
  fi
  # The run may end earlier than the budget when the curriculum is complete; either way the log
  # must number its rows 1..K with K at least the newest checkpoint's episode.
  python3 - "$run/episodes.csv" "$last_episode" "$final" <<'PY' || fail=1
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
eps = [int(r["episode"]) for r in rows]
if eps != list(range(1, len(eps) + 1)) or not int(sys.argv[2]) <= len(eps) <= int(sys.argv[3]):
    print("FAIL episodes.csv numbers %s...%s (%d rows), want 1..K with %s <= K <= %s"
          % (eps[:3], eps[-3:], len(eps), sys.argv[2], sys.argv[3])); sys.exit(1)
PY
fi
# Ctrl-C and SIGTERM (apps/train.cpp's handler): once a few episodes are logged, the signal stops
# the run between two steps; it must exit 0 with an "end" event marked interrupted, a checkpoint
# at the last completed episode (the one episodes.csv ends on) and the policy, and resume from it.
signal_stop() {  # signal_stop SIGNAL
  local sig="$1" dir="$tmp/sig-$1" rc rows
  "$bin/coopnav-train" --config "$src/test/data/configs/kill_resume.json" --out "$dir" --episodes "$budget" >"$tmp/out" 2>"$tmp/err" &
  local pid=$!
  for ((t = 0; t < 600; t++)); do  # up to 60 s for 3 episodes
    [ -f "$dir/episodes.csv" ] && [ "$(wc -l <"$dir/episodes.csv")" -ge 4 ] && break
    sleep 0.1
  done
  kill "-$sig" "$pid"
  wait "$pid"
  rc=$?
  rows=$(($(wc -l <"$dir/episodes.csv") - 1))
  if [ $rc -ne 0 ]; then echo "FAIL $sig: exit $rc: $(tail -n 3 "$tmp/err")"; fail=1; return; fi
  tail -n 1 "$dir/events.jsonl" | grep -q '"event":"end".*"interrupted":true' \
    || { echo "FAIL $sig: the last event is not an interrupted end: $(tail -n 1 "$dir/events.jsonl")"; fail=1; }
  case "$(cat "$dir/LATEST")" in  # checkpoint-<rows>_2 when the periodic save already took the name
    "checkpoint-$rows" | "checkpoint-${rows}_"*) ;;
    *) echo "FAIL $sig: LATEST $(cat "$dir/LATEST"), episodes.csv has $rows rows"; fail=1 ;;
  esac
  [ -f "$dir/policy.safetensors" ] || { echo "FAIL $sig: no policy.safetensors"; fail=1; }
  "$bin/coopnav-train" --out "$dir" --resume --episodes $((rows + 1)) >"$tmp/out" 2>"$tmp/err" \
    || { echo "FAIL $sig: resume after the signal: $(tail -n 3 "$tmp/err")"; fail=1; }
  # The resumed run adds exactly the one episode: rows 1..rows+1, no gap, no duplicate.
  [ "$(tail -n +2 "$dir/episodes.csv" | cut -d, -f1 | tr '\n' ' ')" = "$(seq -s ' ' 1 $((rows + 1))) " ] \
    || { echo "FAIL $sig: episodes.csv after the resume: $(tail -n +2 "$dir/episodes.csv" | cut -d, -f1 | tr '\n' ' ')"; fail=1; }
  echo "signal $sig: stopped after $rows episodes, exit $rc, resumed"
}
signal_stop INT
signal_stop TERM

echo "kill_resume: iterations=$n kills=$kills resumes_logged=$resumes_logged newest_checkpoint_episode=$last_episode status=$fail"
exit $fail
