#!/usr/bin/env bash
# Reproduces the demo policy's table from a fresh clone: collects the expert demonstrations, trains both
# variants side by side (baseline, +spatial), evaluates them in closed loop through pointactd (lockstep)
# in-distribution and under the position and task perturbations, and writes the table.
#   models/train/reproduce.sh [--episodes N] [--steps S] [--out DIR]
#     --episodes: evaluation episodes per condition and variant (default 50)
#     --steps:    training steps per variant (default 10000)
#     --out:      everything lands here (default build/train)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
episodes=50 steps=10000 out=build/train
while [[ $# -gt 0 ]]; do
  case "$1" in
    --episodes) episodes=$2; shift 2 ;;
    --steps) steps=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    -h|--help) sed -n '2,8p' "$0"; exit 0 ;;
    *) echo "reproduce.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
  esac
done
scripts/deps.sh --host
cmake --preset release >/dev/null
cmake --build --preset release --target pointactd pointact-rig pointact-convert pointact-vlm
rel=build/release
echo "== 1/3 collecting 300 expert demonstrations (training region, training tasks)"
rm -rf "$out/data"
$rel/bench/rig/pointact-rig collect --out "$out/data" --episodes 300 --seed 1
echo "== 2/3 training baseline and +spatial, $steps steps each, side by side"
models/train/train_both.sh "$out/data" "$out/ckpt" --steps "$steps"
echo "== 3/3 closed-loop evaluation through pointactd, $episodes episodes per condition"
$rel/bench/rig/pointact-rig eval --pointactd $rel/firmware/pointactd --pointact-vlm $rel/vlm/pointact-vlm \
  --pointact-convert $rel/models/pointact-convert --out "$out/eval" --episodes "$episodes" \
  --variant baseline="$out/ckpt/baseline" --variant spatial="$out/ckpt/spatial"
echo "table: $out/eval/table.md (also table.json, chart.png, contact_sheet.png)"
