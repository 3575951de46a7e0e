# Unit tests mirror the source folders; firmware tests check the built binary itself.
include(GoogleTest)

# pointact_test(<name> SOURCES … DEPS …): one GoogleTest binary, each TEST a ctest entry. Discovery
# runs at test time so cross builds do not run qemu while compiling.
function(pointact_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main pointact_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 120
                       PROPERTIES LABELS "unit")
endfunction()

add_subdirectory(kernels)
add_subdirectory(models)
add_subdirectory(runtime)
add_subdirectory(firmware)
add_subdirectory(bench)
add_subdirectory(calibration)
add_subdirectory(vlm)
add_subdirectory(deploy)
