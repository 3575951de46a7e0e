#!/usr/bin/env bash
# Installs what is missing, builds (preset release), and runs the main job on the built-in synthetic
# rig with the trained demo policy (models/train/checkpoints/spatial, GR00T N1.6 layout, +spatial MLP,
# converted to int8): first closed-loop episodes through pointactd in lockstep, one per condition
# (in-distribution, position perturbation, task perturbation), each reported as success or not; then
# the whole system in real time (pointactd on loopback DDS against the rig's EGL-rendered RGB-D camera,
# the stand-in VLM server through pointact-vlm, backbone and arm): four episodes driven by the policy's
# chunks (a malformed VLM reply first, a position perturbation, a task perturbation, and one where
# pointactd is killed mid-stream and the arm-side executor must hold the arm).
# Prints a per-episode report and writes build/demo/{policy/table.md,report.json,contact_sheet.png,pointactd.log}.
#   scripts/demo.sh [--short]       (--short: one lockstep episode per condition, two real-time episodes)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
scripts/deps.sh --host
cmake --preset release >/dev/null
cmake --build --preset release --target pointactd pointact-rig pointact-convert pointact-vlm
rel=build/release
out=build/demo
mkdir -p "$out"
$rel/firmware/pointactd --version
$rel/firmware/pointactd --self-check --calibration tests/firmware/data/calibration_good.yaml --dds-domain 89 | tail -1
echo "demo: converting the trained demo policy (models/train/checkpoints/spatial) to an int8 device model"
$rel/models/pointact-convert convert --checkpoint models/train/checkpoints/spatial --embodiment new_embodiment \
  --precision int8 --out "$out/model.safetensors" >/dev/null
episodes=3
[[ "${1:-}" == "--short" ]] && episodes=1
echo "demo: the policy in closed loop through pointactd (lockstep), $episodes episode(s) per condition"
$rel/bench/rig/pointact-rig eval --pointactd $rel/firmware/pointactd --pointact-vlm $rel/vlm/pointact-vlm \
  --model-variant spatial="$out/model.safetensors" --episodes "$episodes" --verbose --out "$out/policy" --domain 89
exec $rel/bench/rig/pointact-rig demo --pointactd $rel/firmware/pointactd --pointact-vlm $rel/vlm/pointact-vlm \
  --model "$out/model.safetensors" \
  --out "$out" --domain 90 --check "$@"
