#!/usr/bin/env bash
# Installs what is missing, builds (preset release), and runs the main job on the built-in synthetic
# rig: pointactd with the demo model on loopback DDS against the rig's EGL-rendered RGB-D camera,
# oracle VLM, backbone and arm, for four pick-and-place episodes (one with a malformed VLM reply first,
# one position perturbation, one task perturbation, one executing the policy's chunks).
# Prints a per-episode report and writes build/demo/{report.json,contact_sheet.png,pointactd.log}.
# The demo model is the scaled-down fixture with RANDOM weights: the report says so and claims no success.
#   scripts/demo.sh [--short]       (--short: two episodes)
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
if [[ ! -f "$out/model.safetensors" ]]; then
  echo "demo: generating the demo model (scaled-down GR00T N1.6 head, random weights, int8)"
  /usr/bin/python3 models/tools/make_fixture.py --size small --out "$out/checkpoint" --seed 11 >/dev/null
  $rel/models/pointact-convert convert --checkpoint "$out/checkpoint" --embodiment new_embodiment \
    --precision int8 --out "$out/model.safetensors" >/dev/null
fi
exec $rel/bench/rig/pointact-rig demo --pointactd $rel/firmware/pointactd --pointact-vlm $rel/vlm/pointact-vlm \
  --model "$out/model.safetensors" \
  --out "$out" --domain 90 --check "$@"
