# bench/machine: the machine figures every benchmark is judged against (int8 and fp32 peaks, DRAM read
# bandwidth, the threads' cache-line handoff, CPU description). One throughput loop per ISA file, each compiled with its own flags.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set(_loops src/peak_x86.cpp src/peak_x86_avxvnni.cpp src/peak_x86_avx512.cpp)
  set_source_files_properties(src/peak_x86.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
  set_source_files_properties(src/peak_x86_avxvnni.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mavxvnni")
  set_source_files_properties(src/peak_x86_avx512.cpp PROPERTIES COMPILE_OPTIONS
    "-mavx512f;-mavx512bw;-mavx512vl;-mavx512vnni;-Wno-maybe-uninitialized;-Wno-uninitialized")
else()
  set(_loops src/peak_arm.cpp src/peak_arm_dot.cpp src/peak_arm_i8mm.cpp)
  set_source_files_properties(src/peak_arm_dot.cpp PROPERTIES COMPILE_OPTIONS "-march=armv8.2-a+dotprod")
  set_source_files_properties(src/peak_arm_i8mm.cpp PROPERTIES COMPILE_OPTIONS "-march=armv8.2-a+dotprod+i8mm")
endif()
pointact_library(bench_machine SOURCES src/machine_probe.cpp ${_loops} DEPS pointact::kernels pointact::core)
target_compile_options(bench_machine PRIVATE -O2)
