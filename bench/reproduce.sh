#!/usr/bin/env bash
# Reruns the training runs of a documented section and prints each figure beside the documented
# one (docs/golden-runs.md, "Reproducing a documented section").
#
#   bench/reproduce.sh [--apps DIR] [--out DIR] [--runs A,B] [--episodes N] [--report] SECTION
#
# SECTION
#   2      docs/results.md section 2 (as of 014d83b): safety.json seeds 1-3, stall.json seeds 1-3,
#          escape.json seeds 1-3, passage.json seed 1; runs safety-s1 ... passage-s1. Each is a
#          40-100 minute run on one core (about 9 hours for all ten, one after the other).
#   quick  docs/notebook.md, "quick.json" (2026-12-13): quick.json seeds 1 and 2, the control
#          that still reproduces (5-10 minutes each).
# --apps DIR      the build's apps directory (default build/apps)
# --out DIR       where the run directories go (default runs/reproduce); a run directory that
#                 already holds a finished run is reported without training again, so the
#                 report can be printed later with --report
# --runs A,B      only these runs of the section (names as listed above)
# --episodes N    cap every run's budget at N episodes (a quick look; figures past N read
#                 "not reached")
# --report        train nothing; report the run directories that exist
# The runs use the portable nn kernels, as the documented ones did: COOPNAV_ISA defaults to
# x86-64-v3 here (set COOPNAV_ISA to override). Seconds depend on the machine and its load (the
# documented stall.json and escape.json runs shared two cores two at a time); every other
# figure is deterministic: "same" or "DIFFERS". Exit status 0 when every deterministic figure is
# the documented one, 3 when one differs, 1 when a run is missing or failed.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
apps="$here/build/apps"
out="$here/runs/reproduce"
only=""
cap=""
report_only=0
section=""
while [ $# -gt 0 ]; do
  case "$1" in
    --apps) apps="$2"; shift ;;
    --out) out="$2"; shift ;;
    --runs) only="$2"; shift ;;
    --episodes) cap="$2"; shift ;;
    --report) report_only=1 ;;
    -h|--help) sed -n '2,25p' "${BASH_SOURCE[0]}"; exit 0 ;;
    -*) echo "reproduce.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    *) section="$1" ;;
  esac
  shift
done
[ -n "$section" ] || { echo "usage: bench/reproduce.sh [options] SECTION (2 or quick; --help)" >&2; exit 2; }
export COOPNAV_ISA="${COOPNAV_ISA:-x86-64-v3}"

# The documented figures, one JSON object per run: its command and what the documentation says.
# finish: [episode, seconds, env steps] of the end of the curriculum (null: did not finish);
# stop: the episode the run was stopped at; retro: [checks, failed on xi, failed on eta];
# passes: [stage, episode, env steps, seconds (null: not documented)].
documented() {
  case "$1" in
    2) cat <<'EOF'
{"run": "safety-s1", "config": "safety.json", "seed": 1, "finish": [800, 2343, 356395], "retro": [32, 0, 2],
 "passes": [["maze_01", 50, 22763, 99], ["maze_02", 100, 38522, 189], ["maze_03", 125, 44882, 225],
            ["maze_04", 150, 53170, 301], ["maze_05", 175, 61887, 354], ["maze_06", 200, 70735, 415],
            ["maze_07", 550, 241804, 1605], ["maze_02", 575, 250273, 1666], ["maze_07", 800, 356395, 2343]]}
{"run": "safety-s2", "config": "safety.json", "seed": 2, "finish": null, "stop": [1748, 3760, 583300], "retro": [0, 0, 0],
 "passes": [["maze_01", 275, null, 450]]}
{"run": "safety-s3", "config": "safety.json", "seed": 3, "finish": [1550, 3748, 611218], "retro": [66, 0, 11], "passes": []}
{"run": "stall-s1", "config": "stall.json", "seed": 1, "finish": [725, 2849, 310512], "retro": [29, 0, 2], "passes": []}
{"run": "stall-s2", "config": "stall.json", "seed": 2, "finish": [675, 2553, 277822], "retro": [32, 0, 2],
 "passes": [["maze_02", 150, null, null]]}
{"run": "stall-s3", "config": "stall.json", "seed": 3, "finish": [725, 2845, 307443], "retro": [33, 0, 2], "passes": []}
{"run": "escape-s1", "config": "escape.json", "seed": 1, "finish": [225, 551, 70951], "retro": [23, 0, 1], "passes": []}
{"run": "escape-s2", "config": "escape.json", "seed": 2, "finish": null, "stop": [575, 2416, 232090], "retro": [26, 0, 2],
 "passes": [["maze_07", 300, null, null]]}
{"run": "escape-s3", "config": "escape.json", "seed": 3, "finish": null, "stop": [609, 2414, 237300], "retro": [12, 0, 1], "passes": []}
{"run": "passage-s1", "config": "passage.json", "seed": 1, "finish": [800, 2934, 338849], "retro": [26, 0, 1], "passes": [], "episodes": 2000}
EOF
      ;;
    quick) cat <<'EOF'
{"run": "quick-s1", "config": "quick.json", "seed": 1, "finish": [225, 288.4, 84266], "updates": 16460, "passes": [["maze_01", 225, 84266, 288.4]]}
{"run": "quick-s2", "config": "quick.json", "seed": 2, "finish": [175, 223.6, 67451], "updates": 13100, "passes": [["maze_01", 175, 67451, 223.6]]}
EOF
      ;;
    *) echo "reproduce.sh: no section '$1' (2 or quick)" >&2; exit 2 ;;
  esac
}

plan="$(documented "$section")"
runs=$(printf '%s\n' "$plan" | sed -n 's/^{"run": "\([^"]*\)".*/\1/p')
if [ -n "$only" ]; then
  for r in ${only//,/ }; do
    grep -qx "$r" <<< "$runs" || { echo "reproduce.sh: section $section has no run '$r' (runs: $(echo $runs))" >&2; exit 2; }
  done
  runs=$(tr ',' '\n' <<< "$only")
fi
mkdir -p "$out"
echo "== section $section: code $(git -C "$here" describe --always --dirty 2>/dev/null || echo unknown), COOPNAV_ISA=$COOPNAV_ISA, runs in $out"

finished() { [ -f "$1/events.jsonl" ] && grep -q '"event":"end"' "$1/events.jsonl"; }
if [ $report_only = 0 ]; then
  for r in $runs; do
    line=$(grep "\"run\": \"$r\"" <<< "$plan")
    config=$(sed -n 's/.*"config": "\([^"]*\)".*/\1/p' <<< "$line")
    seed=$(sed -n 's/.*"seed": \([0-9]*\).*/\1/p' <<< "$line")
    budget=$(sed -n 's/.*"episodes": \([0-9]*\).*/\1/p' <<< "$line")
    stop=$(sed -n 's/.*"stop": \[\([0-9]*\),.*/\1/p' <<< "$line")
    [ -n "$stop" ] && budget=$stop   # a run the documentation stopped: the same budget
    [ -n "$cap" ] && { [ -z "$budget" ] || [ "$cap" -lt "$budget" ]; } && budget=$cap
    dir="$out/$r"
    if finished "$dir"; then
      echo "-- $r: $dir holds a finished run; not trained again"
      continue
    fi
    if [ -e "$dir" ]; then
      echo "reproduce.sh: $dir exists but holds no finished run: remove it (a --resume after a mastered stage is not bit-identical, docs/training.md)" >&2
      exit 1
    fi
    cmd=("$apps/coopnav-train" --config "$here/data/configs/$config" --seed "$seed" --out "$dir" ${budget:+--episodes "$budget"})
    echo "-- $r: COOPNAV_ISA=$COOPNAV_ISA ${cmd[*]#$here/}  (log: $dir.log)"
    "${cmd[@]}" > "$dir.log" 2>&1 || { echo "reproduce.sh: $r failed, see $dir.log" >&2; exit 1; }
  done
fi

# The report: every documented figure beside the measured one.
read -r -d '' report_py <<'EOF' || true
import csv, json, os, sys
out, root, cap, names = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4:]
plan = {}
for line in sys.stdin.read().replace("\n ", " ").splitlines():
    if line.strip():
        d = json.loads(line)
        plan[d["run"]] = d

def thresholds(stage):
    path = os.path.join(root, "data", "scenarios", stage + ".json")
    c = json.load(open(path)).get("curriculum", {}) if os.path.exists(path) else {}
    return c.get("tau_eta", 0.80), c.get("tau_xi", 0.20)

def fmt(v):
    if v is None: return "-"
    if isinstance(v, float) and not v.is_integer(): return "%.1f" % v
    return "{:,}".format(int(v))

differs = False
def row(label, doc, got, timing=False, beyond=False):
    """beyond: the documented figure lies past the last episode of this (capped) run."""
    global differs
    if doc is None and got is None: return
    if got is None and beyond:
        verdict = "(past the run's end)"
    elif timing:
        verdict = "" if doc is None or got is None else "(x%.2f)" % (got / doc)
    else:
        verdict = "" if doc is None else ("same" if got == doc else "DIFFERS")
        differs = differs or verdict == "DIFFERS"
    print("  %-34s %16s %16s  %s" % (label, fmt(doc) if not isinstance(doc, str) else doc,
                                     (fmt(got) if not isinstance(got, str) else got) if got is not None else "not reached", verdict))

status = 0
for name in names:
    d = plan[name]
    run = os.path.join(out, name)
    print("\n%s: coopnav-train --config data/configs/%s --seed %d%s" % (name, d["config"], d["seed"],
          "  (budget capped at %d episodes)" % cap if cap else ""))
    if not os.path.exists(os.path.join(run, "events.jsonl")):
        print("  no run in %s" % run); status = 1; continue
    events = [json.loads(l) for l in open(os.path.join(run, "events.jsonl"))]
    rows = list(csv.DictReader(open(os.path.join(run, "episodes.csv"))))
    by_episode = {int(r["episode"]): r for r in rows}
    end = next((e for e in events if e["event"] == "end"), None)
    last = rows[-1] if rows else None
    print("  %-34s %16s %16s" % ("figure", "documented", "measured"))
    done = end is not None and end.get("finished_curriculum", False)
    n = int(last["episode"]) if last else 0
    if d.get("finish"):
        ep, sec, steps = d["finish"]
        short = not done and n < ep
        row("finished the curriculum", "yes", ("yes" if done else "no") if not short else None, beyond=short)
        row("  at episode", ep, n if done else None, beyond=short)
        row("  env steps", steps, int(last["env_steps"]) if done else None, beyond=short)
        row("  seconds", sec, float(last["seconds"]) if done else None, timing=True, beyond=short)
    if d.get("stop"):
        ep, sec, steps = d["stop"]
        row("finished the curriculum", "no", "yes" if done else ("no" if n >= ep else None), beyond=n < ep)
        row("  stopped at episode", ep, n if n >= ep or done else None, beyond=n < ep)
        row("  env steps there", steps, int(by_episode[ep]["env_steps"]) if ep in by_episode else None, beyond=n < ep)
        row("  seconds there", sec, float(by_episode[ep]["seconds"]) if ep in by_episode else None, timing=True, beyond=n < ep)
    if "updates" in d:
        row("updates", d["updates"], int(last["updates"]) if done else None, beyond=not done and n < d["finish"][0])
    if "retro" in d:
        checks = [c for e in events if e["event"] == "evaluation" for c in e.get("retrospective", [])]
        fail_xi = sum(1 for c in checks if c["xi"] > thresholds(c["stage"])[1] + 1e-9)
        fail_eta = sum(1 for c in checks if c["eta"] < thresholds(c["stage"])[0] - 1e-9)
        got = "%d (%d / %d)" % (len(checks), fail_xi, fail_eta) if end is not None else None
        final = done or (d.get("stop") and n >= d["stop"][0])
        row("retrospective checks (xi / eta)", "%d (%d / %d)" % tuple(d["retro"]), got if final else None,
            beyond=not final)
    passes = [e for e in events if e["event"] == "evaluation" and e.get("passed")]
    # Documented passes, each beside the measured pass of the same stage and occurrence.
    seen = {}
    for stage, ep, steps, sec in d.get("passes", []):
        k = seen[stage] = seen.get(stage, 0) + 1
        mine = [p for p in passes if p["stage"] == stage]
        p = mine[k - 1] if len(mine) >= k else None
        label = "%s pass%s" % (stage, " #%d" % k if k > 1 else "")
        beyond = p is None and n < ep and not done
        row(label + ": episode", ep, p["episode"] if p else None, beyond=beyond)
        if steps is not None:
            row(label + ": env steps", steps, p["env_steps"] if p else None, beyond=beyond)
        if sec is not None:
            row(label + ": seconds", sec, float(by_episode[p["episode"]]["seconds"]) if p else None, timing=True, beyond=beyond)
    if passes:
        print("  measured passes: " + ", ".join("%s %d" % (p["stage"], p["episode"]) for p in passes))
sys.exit(status or (3 if differs else 0))
EOF
# shellcheck disable=SC2086
printf '%s\n' "$plan" | python3 -c "$report_py" "$out" "$here" "${cap:-0}" $runs
