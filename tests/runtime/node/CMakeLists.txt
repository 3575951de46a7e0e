# The node over loopback DDS with the small device model (tests/runtime/CMakeLists.txt). Host only.
if(NOT CMAKE_CROSSCOMPILING)
  foreach(_t node_loopback_test node_zero_alloc_test node_pi05_loopback_test)
    if(_t STREQUAL node_zero_alloc_test AND POINTACT_SANITIZE)
      continue()  # the sanitizers own malloc; the interposer would fight them
    endif()
    add_executable(${_t} ${_t}.cpp)
    target_link_libraries(${_t} PRIVATE pointact::node GTest::gtest GTest::gtest_main pointact_warnings)
    target_include_directories(${_t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/..)
    gtest_discover_tests(${_t} DISCOVERY_MODE PRE_TEST
                         PROPERTIES ENVIRONMENT "POINTACT_SMALL_MODEL=${POINTACT_SMALL_MODEL}"
                                    FIXTURES_REQUIRED small_model
                                    LABELS "integration" TIMEOUT 300 RUN_SERIAL TRUE)
  endforeach()
endif()

# The control loop's pacing (a private header of runtime/node).
pointact_test(rate_pacer_test SOURCES rate_pacer_test.cpp DEPS pointact::node)
target_include_directories(rate_pacer_test PRIVATE ${PROJECT_SOURCE_DIR}/runtime/node/src)
