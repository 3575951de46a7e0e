pointact_test(kernels_test
  SOURCES isa_test.cpp thread_pool_test.cpp qgemm_test.cpp wgemm_test.cpp sgemm_test.cpp ops_test.cpp
          attention_test.cpp qffn_test.cpp
  DEPS pointact::kernels)

# The dispatcher must honour POINTACT_MAX_ISA: the same binary, capped at each level, must report
# exactly that level (or the nearest lower one the CPU has).
set(_levels scalar)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  list(APPEND _levels avx2 avxvnni avx512vnni)
else()
  list(APPEND _levels neon neondot neoni8mm)
endif()
foreach(_isa IN LISTS _levels)
  add_test(NAME kernels_max_isa_${_isa} COMMAND kernels_test --gtest_filter=IsaFromEnvironment.*)
  set_tests_properties(kernels_max_isa_${_isa} PROPERTIES ENVIRONMENT "POINTACT_MAX_ISA=${_isa}" LABELS "kernels")
endforeach()

# On aarch64 (under qemu) the whole suite also runs on emulated cores that lack dotprod and i8mm, so the
# dispatch really changes with the CPU and not only with the cap.
if(CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_PROCESSOR MATCHES "aarch64")
  foreach(_cpu cortex-a72 cortex-a76 max,sve=off)
    string(REGEX REPLACE "[^a-z0-9]" "_" _name "${_cpu}")
    add_test(NAME kernels_qemu_${_name} COMMAND kernels_test)
    set_tests_properties(kernels_qemu_${_name} PROPERTIES ENVIRONMENT "QEMU_CPU=${_cpu}" LABELS "kernels")
  endforeach()
endif()
