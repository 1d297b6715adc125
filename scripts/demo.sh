#!/usr/bin/env bash
# The main job of the README's first command. Today: validate the built-in scenarios and fly a
# short rollout on each; it becomes a train + evaluate demo once the training loop lands.
set -euo pipefail
build_dir="${1:-build}"
bin="$build_dir/apps"
echo "== Built-in scenarios"
"$bin/coopnav-inspect" validate maze_01 maze_02 maze_03 maze_04 maze_05 maze_06 maze_07 maze_mix
echo
echo "== Random-policy rollouts (4 episodes each)"
for m in maze_01 maze_05 maze_07 maze_mix; do
  "$bin/coopnav-inspect" rollout "$m" --policy random --episodes 4 --seed 1
done
echo
echo "== One straight-line (greedy) episode per scenario"
for m in maze_01 maze_04 maze_07 maze_mix; do
  "$build_dir/examples/example_step_simulator" "$m"
done
