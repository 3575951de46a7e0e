#!/usr/bin/env bash
# Trains both variants of the demo policy side by side, one process per core with one thread each
# (issue 13's sizing: two 1-thread processes beat one 2-thread one), from the same data, seed and step
# count. OPENBLAS_CORETYPE / OPENBLAS_L2_SIZE are unset for the training only: set, they slow Debian's
# torch by half here; they stay set everywhere else (tests, CI).
#   models/train/train_both.sh DATA OUT [train.py options...]   → OUT/baseline, OUT/spatial, OUT/*.log
set -euo pipefail
if [[ $# -lt 2 ]]; then
  echo "usage: models/train/train_both.sh DATA OUT [train.py options...]" >&2
  exit 2
fi
data=$1 out=$2
shift 2
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
mkdir -p "$out"
pids=()
for v in baseline spatial; do
  env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 \
    /usr/bin/python3 "$here/train.py" --data "$data" --out "$out/$v" --variant "$v" --threads 1 "$@" \
    > "$out/$v.log" 2>&1 &
  pids+=($!)
done
echo "training baseline and spatial (logs: $out/baseline.log, $out/spatial.log)"
rc=0
for p in "${pids[@]}"; do wait "$p" || rc=1; done
for v in baseline spatial; do tail -1 "$out/$v.log"; done
exit $rc
