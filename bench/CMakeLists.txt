# bench/: throughput benchmarks (kernels now; the head, the pipeline and the simulated rig later).
# Off by default: benchmarks need peers (oneDNN) that tests never need. bench/kernels.sh turns it on.
option(POINTACT_BUILD_BENCH "Build the benchmarks (needs libbenchmark-dev, libdnnl-dev)" OFF)
if(POINTACT_BUILD_BENCH)
  add_subdirectory(kernels)
endif()
