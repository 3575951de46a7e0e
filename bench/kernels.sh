#!/usr/bin/env bash
# Builds and runs the kernel benchmark (bench/kernels) on this machine: pointact's int8/fp32 kernels on
# the GR00T N1.6 head's GEMM shapes next to the measured int8 peak, DRAM read bandwidth, oneDNN's int8
# matmul and Eigen's fp32 GEMM, all in one run. Installs the benchmark-only packages when missing.
# Output: build/bench/results/kernels.json (Google Benchmark) and kernels.md (the table).
# Options are passed to the benchmark binary (e.g. --benchmark_filter=M17, --benchmark_min_time=0.5,
# --rounds=N: pointact and oneDNN alternate shape by shape N times, default 3, each figure the best round).
# POINTACT_MAX_ISA caps the kernels' instruction set as everywhere else.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
need=()
for p in libbenchmark-dev libdnnl-dev libeigen3-dev; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || need+=("$p")
done
if ((${#need[@]})); then
  echo "bench: installing ${need[*]}"
  apt-get update -q >/dev/null
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${need[@]}"
fi
scripts/deps.sh --host
cmake -S . -B build/bench -G Ninja -DCMAKE_BUILD_TYPE=Release -DPOINTACT_BUILD_TESTS=OFF -DPOINTACT_BUILD_BENCH=ON >/dev/null
cmake --build build/bench --target kernels_bench -j2
mkdir -p build/bench/results
echo "bench: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(nproc) CPUs; this takes a few minutes"
# Unset for this command only: they slow the oneDNN/OpenBLAS peers on some CPUs (see the env notes).
env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE ./build/bench/bench/kernels/kernels_bench \
  --benchmark_min_time=0.2 --benchmark_out=build/bench/results/kernels.json --benchmark_out_format=json \
  --markdown=build/bench/results/kernels.md "$@"
cat build/bench/results/kernels.md
