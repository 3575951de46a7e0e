#!/usr/bin/env bash
# Installs what is missing, builds pointactd (preset release), and runs the main job.
# Until the synthetic rig exists the main job is pointactd's start-up self-check: the camera geometry
# chain on synthetic data (every distortion model, a plane lifted into the base frame) and a
# Cyclone DDS participant on loopback. Extra arguments go to pointactd (e.g. --calibration FILE).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
scripts/deps.sh --host
cmake --preset release >/dev/null
cmake --build --preset release --target pointactd
./build/release/firmware/pointactd --version
./build/release/firmware/pointactd --self-check \
  --calibration tests/firmware/data/calibration_good.yaml "$@"
