#!/usr/bin/env bash
# One command for the head's throughput story on this machine: builds pointact-bench (Release), makes the
# full-size GR00T N1.6 fixture once (random weights, bf16, ~2.9 GB in build/bench/fixture; never committed)
# with horizon 16, 24 and 50 views of it, runs `pointact-bench head | pipeline | memory`, runs the same
# checkpoint, inputs and noise through PyTorch (bench/peer, Debian's python3-torch, installed here on
# demand), and writes into build/bench/results:
#   head-rR.json peer-rR-t1.json peer-rR-t2.json   the raw reports of round R (peer-rR-tT-blas-auto.json:
#                                                   fp32 again with OPENBLAS_CORETYPE unset, where it is set)
#   pipeline.json memory.json                       the raw reports (once)
#   compare.json compare.md                         side by side, with the targets checked, and each missed
#                                                   floor target explained part by part (round 1's profile)
#   compare.png                                     the chart
# pointact and the peer run interleaved, A B A B … (--rounds, default 3): on a noisy 2-vCPU machine a
# slow minute then hits both, and the report gives each figure's median over the rounds with min and
# max. The PyTorch peer tries every quantised engine and setting its build offers (bench/peer).
# Options: --quick (horizon 16 only, 10 chunks, 2 rounds: about 30 minutes), --chunks N (default 30),
# --rounds N, --no-peer. The full run takes hours on a 2-core machine: the peer's fp32 and QNNPACK
# configurations at horizon 50 dominate. The peer needs about 10 GB of memory at this size.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
quick=0 chunks=30 peer=1 peer_chunks=10 rounds=3 rounds_set=0
while (($#)); do
  case "$1" in
    --quick) quick=1; chunks=10; peer_chunks=5 ;;
    --chunks) chunks="$2"; shift ;;
    --rounds) rounds="$2"; rounds_set=1; shift ;;
    --no-peer) peer=0 ;;
    -h|--help) sed -n '2,18p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "compare.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
  shift
done
((quick && !rounds_set)) && rounds=2
[[ $rounds =~ ^[1-9][0-9]*$ ]] || { echo "compare.sh: --rounds wants a positive integer, not '$rounds'" >&2; exit 2; }

scripts/deps.sh --host
# The peer: Debian's PyTorch with OpenBLAS behind it (Debian's torch is built against the generic BLAS
# interface; without libopenblas0 that is the netlib reference BLAS, ~30x slower: no fair peer).
peer_pkgs=()
for p in python3-torch libopenblas0-pthread; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || peer_pkgs+=("$p")
done
if ((peer)) && ((${#peer_pkgs[@]})); then
  echo "compare: installing ${peer_pkgs[*]} (the PyTorch peer; benchmarks only)"
  apt-get update -q >/dev/null
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${peer_pkgs[@]}"
fi
cmake --preset release >/dev/null
cmake --build --preset release --target pointact-bench pointact-bench-chart
bin=build/release/bench

fx=build/bench/fixture
if [[ ! -f $fx/full/.complete ]]; then
  echo "compare: writing the full-size fixture to $fx/full (random weights; about a minute)"
  rm -rf "$fx/full"
  /usr/bin/python3 models/tools/make_fixture.py --size full --dtype bf16 --seed 1 --out "$fx/full"
  touch "$fx/full/.complete"
fi
# Other horizons are the same weights with another action_horizon in config.json (position_embedding has
# 1024 rows): views with symbolic links, no second copy.
ckpts=(--checkpoint "$fx/full")
horizons=(24 50)
((quick)) && horizons=()
for h in "${horizons[@]}"; do
  d=$fx/full-h$h
  mkdir -p "$d"
  for f in "$fx"/full/*; do
    [[ $(basename "$f") == config.json ]] || ln -sfn "../full/$(basename "$f")" "$d/$(basename "$f")"
  done
  /usr/bin/python3 -c 'import json,sys; c=json.load(open(sys.argv[1])); c["action_horizon"]=int(sys.argv[3]); json.dump(c, open(sys.argv[2],"w"), indent=1)' \
    "$fx/full/config.json" "$d/config.json" "$h"
  ckpts+=(--checkpoint "$d")
done

out=build/bench/results
mkdir -p "$out/io"
echo "compare: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(nproc) CPUs"
rm -f "$out"/head*.json "$out"/peer*.json
peer_ckpts=()
for ((i = 1; i < ${#ckpts[@]}; i += 2)); do peer_ckpts+=(--checkpoint "${ckpts[i]}"); done
for ((r = 1; r <= rounds; r++)); do
  echo "compare: round $r of $rounds: pointact"
  io=()
  # Round 1 also saves its chunks for the peer's agreement check, and times every op of 3 more chunks per
  # configuration (after its timed ones): compare.md explains a missed floor target part by part from it.
  ((r == 1)) && io=(--save-io "$out/io" --profile 3)
  "$bin/tool/pointact-bench" head "${ckpts[@]}" --embodiment 10 --chunks "$chunks" --json "$out/head-r$r.json" \
    --markdown "$out/head-r$r.md" "${io[@]}"
  if ((peer)); then
    echo "compare: round $r of $rounds: the PyTorch peer"
    # One process per thread count: OpenBLAS sizes its own thread pool when it loads.
    for t in 1 2; do
      OPENBLAS_NUM_THREADS=$t OMP_NUM_THREADS=$t /usr/bin/python3 bench/peer/gr00t_head_torch.py "${peer_ckpts[@]}" \
        --embodiment 10 --io "$out/io" --threads "$t" --chunks "$peer_chunks" --json "$out/peer-r$r-t$t.json"
      # fp32 again with OpenBLAS choosing its kernels itself, where the environment forces a core type.
      if [[ -n ${OPENBLAS_CORETYPE:-} ]]; then
        env -u OPENBLAS_CORETYPE OPENBLAS_NUM_THREADS=$t OMP_NUM_THREADS=$t /usr/bin/python3 \
          bench/peer/gr00t_head_torch.py "${peer_ckpts[@]}" --embodiment 10 --io "$out/io" --threads "$t" \
          --precision fp32 --chunks "$peer_chunks" --json "$out/peer-r$r-t$t-blas-auto.json"
      fi
    done
  fi
done
"$bin/tool/pointact-bench" pipeline --checkpoint "$fx/full" --embodiment 10 --precision int8 --threads 1,2 \
  --json "$out/pipeline.json" --markdown "$out/pipeline.md"
"$bin/tool/pointact-bench" memory "${ckpts[@]}" --embodiment 10 --threads 2 --json "$out/memory.json" \
  --markdown "$out/memory.md"
/usr/bin/python3 bench/compare_report.py "$out"
"$bin/chart/pointact-bench-chart" "$out/compare.json" "$out/compare.png"
echo "compare: wrote $out/compare.json, $out/compare.md and $out/compare.png"
