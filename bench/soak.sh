#!/usr/bin/env bash
# A soak under faults: pointactd and pointact-vlm against the rig at full rate for N minutes while a fault
# is injected every few seconds (pointact-rig soak: malformed, failed and wrong-size VLM answers, camera
# and robot-state gaps, stale VL features, clock jumps of ±5 s, pointact-vlm and arm-executor restarts).
# Reports chunks published / received / lost, pointactd's resident memory over time, tick p99 and every
# hold with its reasons and cause; exit 1 if a chunk was lost, a hold had no reason, memory grew beyond
# the bound after warm-up, a fault did not land or pointactd did not recover from it before the next one
# (0.5 s of health naming none of the reasons the fault causes), or pointactd died.
#   bench/soak.sh --minutes N [--build-dir DIR] [--out DIR] [--domain D] [-- MORE pointact-rig soak OPTIONS]
# --build-dir: an already built tree holding firmware/pointactd, vlm/pointact-vlm, bench/rig/pointact-rig
# and models/pointact-convert (default: build/release, built here with demo.sh's targets).
# --out: default build/soak (soak.json, pointactd.log, pointact-vlm.log). The model is the demo's:
# the scaled-down GR00T N1.6 head with random weights, int8 (the soak tests the runtime, not a policy).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
minutes="" build="" out=build/soak domain=97 extra=()
while (($#)); do
  case "$1" in
    --minutes) minutes="${2:?--minutes needs a value}"; shift 2 ;;
    --build-dir) build="${2:?--build-dir needs a value}"; shift 2 ;;
    --out) out="${2:?--out needs a value}"; shift 2 ;;
    --domain) domain="${2:?--domain needs a value}"; shift 2 ;;
    --) shift; extra=("$@"); break ;;
    -h|--help) sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "soak.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[[ -n $minutes ]] || { echo "soak.sh: --minutes N is required (see --help)" >&2; exit 2; }
[[ $minutes =~ ^[0-9]+([.][0-9]+)?$ ]] || { echo "soak.sh: --minutes: expected a number, found '$minutes'" >&2; exit 2; }
if [[ -z $build ]]; then
  build=build/release
  echo "soak.sh: building preset release (pointactd, pointact-rig, pointact-vlm, pointact-convert)"
  cmake --preset release >/dev/null
  cmake --build --preset release --target pointactd pointact-rig pointact-convert pointact-vlm
fi
for b in firmware/pointactd vlm/pointact-vlm bench/rig/pointact-rig models/pointact-convert; do
  [[ -x $build/$b ]] || { echo "soak.sh: $build/$b missing: build it first" >&2; exit 2; }
done
mkdir -p "$out"
if [[ ! -f $out/model.safetensors ]]; then
  echo "soak.sh: generating the demo model (scaled-down GR00T N1.6 head, random weights, int8)"
  /usr/bin/python3 models/tools/make_fixture.py --size small --out "$out/checkpoint" --seed 11 >/dev/null
  "$build/models/pointact-convert" convert --checkpoint "$out/checkpoint" --embodiment new_embodiment \
    --precision int8 --out "$out/model.safetensors" >/dev/null
fi
exec "$build/bench/rig/pointact-rig" soak --minutes "$minutes" --check --pointactd "$build/firmware/pointactd" \
  --pointact-vlm "$build/vlm/pointact-vlm" --model "$out/model.safetensors" --out "$out" --domain "$domain" \
  "${extra[@]}"
