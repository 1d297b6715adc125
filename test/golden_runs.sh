#!/usr/bin/env bash
# Golden runs (docs/golden-runs.md): fixed short training runs whose outputs are committed, so that
# a change which alters training fails a test instead of surfacing weeks later as a documented
# figure that no longer reproduces. Each run trains from a config in test/data/golden/ at
# rl.threads 1 and compares, against test/data/golden/fingerprints.txt,
#   - episodes.csv without its wall-clock `seconds` column,
#   - events.jsonl without its "seconds" fields,
#   - the final policy.safetensors (bytes),
# by sha256. The stripped episodes.csv and events.jsonl of every run are committed beside it
# (test/data/golden/expected/KERNELS/RUN/), so a failure names the first differing episode and
# its columns.
#
#   test/golden_runs.sh [--run RUN]... [--kernels portable|avx512]... [BUILD_APPS_DIR [SOURCE_DIR]]
#   test/golden_runs.sh --update [--run RUN]... [--kernels K]... [BUILD_APPS_DIR [SOURCE_DIR]]
#
# Runs: quick (data/configs/quick.json, 12 episodes), mappo (data/configs/mappo.json, 12 episodes)
# and curriculum (safety.json + C_stall on two small stages: 4 passes, 3 retrospective checks, 2
# reinstatements). Kernels: portable (COOPNAV_ISA=x86-64-v3, the numbers of docs/results.md) and
# avx512 (COOPNAV_ISA=x86-64-v4; skipped, exit 77, where the CPU or the build has no AVX-512).
# Default: every run on every kernel set. BUILD_APPS_DIR defaults to SOURCE_DIR/build/apps.
#
# The numbers depend on the compiler and the build flags as well as on the code (GCC contracts
# a*b+c into FMAs under -march=x86-64-v3), so fingerprints.txt names the build they were made
# with (compiler, build type, -march, from BUILD_APPS_DIR/../CMakeCache.txt); another build
# skips (exit 77) with both named. --update rewrites the fingerprints of the selected runs for
# this build; commit them with a sentence saying why training changed.
# Exit status: 0 identical, 1 different (or a run failed), 77 skipped.
set -euo pipefail

src_default="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
update=0
runs=()
kernels=()
positional=()
while [ $# -gt 0 ]; do
  case "$1" in
    --update) update=1 ;;
    --run) runs+=("$2"); shift ;;
    --kernels) kernels+=("$2"); shift ;;
    -h|--help) sed -n '2,27p' "${BASH_SOURCE[0]}"; exit 0 ;;
    -*) echo "golden_runs: unknown option $1 (see --help)" >&2; exit 2 ;;
    *) positional+=("$1") ;;
  esac
  shift
done
src="$(cd "${positional[1]:-$src_default}" && pwd)"
apps="$(cd "${positional[0]:-$src/build/apps}" && pwd)"
golden="$src/test/data/golden"
fingerprints="$golden/fingerprints.txt"
[ ${#runs[@]} -gt 0 ] || runs=(quick mappo curriculum)
[ ${#kernels[@]} -gt 0 ] || kernels=(portable avx512)
for r in "${runs[@]}"; do
  [ -f "$golden/$r.json" ] || { echo "golden_runs: no run '$r' (test/data/golden/$r.json)" >&2; exit 2; }
done
# The one command that recomputes the fingerprints (from the source directory).
update_hint="bash test/golden_runs.sh --update"
[ "$apps" = "$src/build/apps" ] || update_hint="$update_hint $apps"

# The build the numbers come from: compiler, build type and target flags of BUILD_APPS_DIR/..
cache="$apps/../CMakeCache.txt"
cache_value() { sed -n "s/^$1:[A-Z]*=//p" "$cache" | head -1; }
if [ -f "$cache" ]; then
  compiler_version=$(sed -n 's/^set(CMAKE_CXX_COMPILER_VERSION "\(.*\)")/\1/p' "$apps"/../CMakeFiles/*/CMakeCXXCompiler.cmake 2>/dev/null | head -1)
  compiler_id=$(sed -n 's/^set(CMAKE_CXX_COMPILER_ID "\(.*\)")/\1/p' "$apps"/../CMakeFiles/*/CMakeCXXCompiler.cmake 2>/dev/null | head -1)
  native=$(cache_value COOPNAV_NATIVE)
  arch=$(cache_value COOPNAV_ARCH)
  case "$native" in ON|on|1|TRUE|true) arch=native ;; esac
  build="$compiler_id $compiler_version $(cache_value CMAKE_BUILD_TYPE) march=${arch:-default} sanitize=$(cache_value COOPNAV_SANITIZE)"
else
  build="unknown (no $cache)"
fi
recorded_build=$(sed -n 's/^build: //p' "$fingerprints" 2>/dev/null || true)
if [ $update = 0 ] && [ "$recorded_build" != "$build" ]; then
  echo "golden_runs: skipped: the fingerprints were made with '$recorded_build', this build is '$build'"
  echo "  (numbers depend on compiler and flags; '$update_hint' makes fingerprints for this build)"
  exit 77
fi

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

events() { sed -E -e 's/,"seconds":[-0-9.e+]+//g' -e 's/"seconds":[-0-9.e+]+,?//g' "$1"; }
episodes() {  # episodes.csv without its seconds column
  awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) if ($i == "seconds") s = i }
           { line = ""; for (i = 1; i <= NF; ++i) if (i != s) line = line (line == "" ? "" : ",") $i; print line }' "$1"
}
# first_difference EXPECTED ACTUAL: the first episode whose row differs and the columns that do.
first_difference() {
  awk -F, 'NR == FNR { row[FNR] = $0; n = FNR; next }
           FNR == 1 { split($0, names, ",")
                      if (row[1] != $0) { print "the columns differ: " $0; found = 1; exit }
                      next }
           { if (!(FNR in row)) { printf "episode %s: the expected run has only %d episodes\n", $1, n - 1; found = 1; exit }
             if (row[FNR] != $0) {
               split(row[FNR], a, ","); cols = ""
               for (i = 1; i <= NF; ++i) if (a[i] != $i) cols = cols (cols == "" ? "" : ", ") names[i]
               printf "first differing episode %s; columns: %s\n", $1, cols; found = 1; exit } }
           END { if (!found && FNR < n) printf "the run has %d episodes, the expected one %d\n", FNR - 1, n - 1 }' "$1" "$2"
}
# column CSV NAME: the last row's value of column NAME.
column() { awk -F, -v name="$2" 'NR == 1 { for (i = 1; i <= NF; ++i) if ($i == name) c = i } END { print $c }' "$1"; }

status=0
skipped=0
new_lines=()
for k in "${kernels[@]}"; do
  case "$k" in
    portable) isa=x86-64-v3 ;;
    avx512) isa=x86-64-v4 ;;
    *) echo "golden_runs: unknown kernels '$k' (portable or avx512)" >&2; exit 2 ;;
  esac
  for r in "${runs[@]}"; do
    out="$work/$k-$r"
    # Stage paths in the configs are relative to test/data/golden, and are logged as written.
    t0=$(date +%s%N)
    if ! (cd "$golden" && COOPNAV_ISA=$isa "$apps/coopnav-train" --config "$r.json" --out "$out" > "$out.log" 2>&1); then
      if [ $k = avx512 ] && grep -q 'COOPNAV_ISA=x86-64-v4' "$out.log"; then
        echo "golden_runs: $k $r: skipped: $(grep -m1 'COOPNAV_ISA' "$out.log")"
        skipped=1
        continue
      fi
      echo "golden_runs: $k $r: coopnav-train failed:"; tail -5 "$out.log"; status=1; continue
    fi
    t1=$(date +%s%N)
    mkdir -p "$out.stripped"
    episodes "$out/episodes.csv" > "$out.stripped/episodes.csv"
    events "$out/events.jsonl" > "$out.stripped/events.jsonl"
    cp "$out/policy.safetensors" "$out.stripped/policy.safetensors"
    ds=$(((t1 - t0) / 100000000))  # tenths of a second
    summary="$(($(wc -l < "$out/episodes.csv") - 1)) episodes, $(column "$out/episodes.csv" env_steps) env steps, $((ds / 10)).$((ds % 10)) s"
    same=1
    for f in episodes.csv events.jsonl policy.safetensors; do
      sum=$(sha256sum "$out.stripped/$f" | cut -d' ' -f1)
      if [ $update = 1 ]; then
        new_lines+=("$k $r $f $sum")
        continue
      fi
      expected=$(awk -v k=$k -v r=$r -v f=$f '$1 == k && $2 == r && $3 == f { print $4 }' "$fingerprints")
      if [ -z "$expected" ]; then
        echo "golden_runs: $k $r $f: no fingerprint in test/data/golden/fingerprints.txt (run '$update_hint')"
        same=0
        status=1
      elif [ "$sum" != "$expected" ]; then
        echo "golden_runs: FAILED: $k $r: $f differs from its fingerprint (training changed)"
        same=0
        ref="$golden/expected/$k/$r/$f"
        if [ -f "$ref" ] && [ $f = episodes.csv ]; then
          echo "  $(first_difference "$ref" "$out.stripped/$f" || true)"
        elif [ -f "$ref" ]; then
          diff "$ref" "$out.stripped/$f" | head -4 | sed 's/^/  /' || true  # diff exits 1
        fi
        status=1
      fi
    done
    if [ $update = 1 ]; then
      mkdir -p "$golden/expected/$k/$r"
      cp "$out.stripped/episodes.csv" "$out.stripped/events.jsonl" "$golden/expected/$k/$r/"
      echo "golden_runs: $k $r: recorded ($summary)"
    elif [ $same = 1 ]; then
      echo "golden_runs: $k $r: identical ($summary)"
    fi
  done
done

if [ $update = 1 ]; then
  [ $status = 0 ] || { echo "golden_runs: a run failed; fingerprints not written" >&2; exit 1; }
  # Keep the lines of the runs not recomputed now (another kernel set, or --run).
  kept=()
  if [ -f "$fingerprints" ] && [ "$recorded_build" = "$build" ]; then
    while read -r k r f sum; do
      case "$k" in ''|'#'*|build:) continue ;; esac
      for line in "${new_lines[@]}"; do
        case "$line" in "$k $r $f "*) continue 2 ;; esac
      done
      kept+=("$k $r $f $sum")
    done < "$fingerprints"
  fi
  {
    echo "# Golden runs: test/golden_runs.sh, docs/golden-runs.md. One line per kernel set, run and file:"
    echo "# sha256 of episodes.csv without 'seconds', events.jsonl without \"seconds\", policy.safetensors."
    echo "# After a change meant to alter training: $update_hint, then commit test/data/golden/."
    echo "build: $build"
    printf '%s\n' "${kept[@]}" "${new_lines[@]}" | sort -k1,1 -k2,2 -k3,3
  } > "$fingerprints.tmp"
  mv "$fingerprints.tmp" "$fingerprints"
  echo "golden_runs: wrote $fingerprints ($build)"
  exit 0
fi
if [ $status != 0 ]; then
  echo "golden_runs: if this change is meant to alter training, recompute the fingerprints with"
  echo "  $update_hint"
  echo "and commit test/data/golden/ saying why training changed (docs/golden-runs.md)."
  exit 1
fi
[ $skipped = 0 ] || exit 77
exit 0
