# bench/kernels: Google Benchmark over the head's GEMM shapes, with oneDNN and Eigen as peers in the same
# run. Benchmark-only dependencies (libbenchmark-dev, libdnnl-dev); bench/kernels.sh installs them.
find_package(benchmark REQUIRED)
find_package(OpenMP REQUIRED)
find_library(POINTACT_DNNL_LIBRARY NAMES dnnl REQUIRED)
find_path(POINTACT_DNNL_INCLUDE_DIR oneapi/dnnl/dnnl.hpp REQUIRED)

if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set(_loops peak_x86.cpp peak_x86_avxvnni.cpp peak_x86_avx512.cpp)
  set_source_files_properties(peak_x86.cpp PROPERTIES COMPILE_OPTIONS "-mavx2")
  set_source_files_properties(peak_x86_avxvnni.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mavxvnni")
  set_source_files_properties(peak_x86_avx512.cpp PROPERTIES COMPILE_OPTIONS
    "-mavx512f;-mavx512bw;-mavx512vl;-mavx512vnni;-Wno-maybe-uninitialized;-Wno-uninitialized")
else()
  set(_loops peak_arm.cpp peak_arm_dot.cpp peak_arm_i8mm.cpp)
  set_source_files_properties(peak_arm_dot.cpp PROPERTIES COMPILE_OPTIONS "-march=armv8.2-a+dotprod")
  set_source_files_properties(peak_arm_i8mm.cpp PROPERTIES COMPILE_OPTIONS "-march=armv8.2-a+dotprod+i8mm")
endif()
add_executable(kernels_bench kernels_bench.cpp machine_probe.cpp ${_loops})
target_include_directories(kernels_bench SYSTEM PRIVATE ${POINTACT_DNNL_INCLUDE_DIR})
target_link_libraries(kernels_bench PRIVATE pointact::kernels benchmark::benchmark ${POINTACT_DNNL_LIBRARY}
                      OpenMP::OpenMP_CXX Eigen3::Eigen pointact_warnings)
target_compile_options(kernels_bench PRIVATE -O2)
