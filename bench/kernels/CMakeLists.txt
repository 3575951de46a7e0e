# bench/kernels: Google Benchmark over the head's GEMM shapes, with oneDNN and Eigen as peers in the same
# run. Benchmark-only dependencies (libbenchmark-dev, libdnnl-dev); bench/kernels.sh installs them.
find_package(benchmark REQUIRED)
find_package(OpenMP REQUIRED)
find_library(POINTACT_DNNL_LIBRARY NAMES dnnl REQUIRED)
find_path(POINTACT_DNNL_INCLUDE_DIR oneapi/dnnl/dnnl.hpp REQUIRED)

add_executable(kernels_bench kernels_bench.cpp)
target_include_directories(kernels_bench SYSTEM PRIVATE ${POINTACT_DNNL_INCLUDE_DIR})
target_link_libraries(kernels_bench PRIVATE pointact::kernels pointact::bench_machine benchmark::benchmark
                      ${POINTACT_DNNL_LIBRARY} OpenMP::OpenMP_CXX Eigen3::Eigen pointact_warnings)
target_compile_options(kernels_bench PRIVATE -O2)
