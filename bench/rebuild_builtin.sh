#!/usr/bin/env bash
# Rebuilds the shipped team's weights (data/policies/builtin/policy.safetensors) from its recipe,
# data/policies/builtin/recipe.json ({"config": ..., "seed": ..., "isa": ...}), and checks them
# byte for byte against the shipped file (data/policies/README.md).
#
#   bench/rebuild_builtin.sh [--apps DIR] [--out DIR]
#
# --apps DIR  the build's apps directory (default build/apps)
# --out DIR   the run directory to train into (default runs/rebuild-builtin; replaced)
# The run uses the recipe's nn kernels (COOPNAV_ISA, x86-64-v3: the portable path every x86-64-v3
# CPU runs) and one thread, as the shipped run did. The weights depend on the compiler and the
# build flags too (GCC contracts a*b+c into FMAs under -march=x86-64-v3): the default Release
# build of the README's commands on Debian 12. Exit status 0 when the weights are identical, 1
# when they differ or the run failed.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
apps="$here/build/apps"
out="$here/runs/rebuild-builtin"
while [ $# -gt 0 ]; do
  case "$1" in
    --apps) apps="$(cd "$2" && pwd)"; shift ;;
    --out) out="$2"; shift ;;
    -h|--help) sed -n '2,14p' "${BASH_SOURCE[0]}"; exit 0 ;;
    *) echo "rebuild_builtin.sh: unknown argument $1" >&2; exit 2 ;;
  esac
  shift
done
builtin="$here/data/policies/builtin"
read -r config seed isa < <(python3 -c '
import json, sys
r = json.load(open(sys.argv[1]))
print(r["config"], r["seed"], r["isa"])' "$builtin/recipe.json")
rm -rf "$out"
echo "training $config seed $seed on the $isa kernels into $out"
COOPNAV_ISA="$isa" "$apps/coopnav-train" --config "$here/$config" --seed "$seed" --out "$out" | tail -n 2
want="$(sha256sum < "$builtin/policy.safetensors" | cut -d' ' -f1)"
got="$(sha256sum < "$out/policy.safetensors" | cut -d' ' -f1)"
echo "shipped policy.safetensors $want"
echo "rebuilt policy.safetensors $got"
if [ "$want" = "$got" ]; then echo "identical"; exit 0; fi
echo "DIFFERENT"
exit 1
