pointact_test(pipeline_test SOURCES subgoal_test.cpp node_config_test.cpp vl_features_test.cpp prefix_kv_test.cpp
              DEPS pointact::pipeline pointact::node)
target_compile_definitions(pipeline_test PRIVATE POINTACT_EXAMPLE_CONFIG="${PROJECT_SOURCE_DIR}/firmware/pointactd/pointactd.yaml")

# Pipeline::tick on a fake clock, no DDS, with the small device model (tests/runtime/CMakeLists.txt). Host only.
if(NOT CMAKE_CROSSCOMPILING)
  add_executable(pipeline_tick_test pipeline_tick_test.cpp)
  target_link_libraries(pipeline_tick_test PRIVATE pointact::pipeline GTest::gtest GTest::gtest_main pointact_warnings)
  target_include_directories(pipeline_tick_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
  gtest_discover_tests(pipeline_tick_test DISCOVERY_MODE PRE_TEST
                       PROPERTIES ENVIRONMENT "POINTACT_SMALL_MODEL=${POINTACT_SMALL_MODEL}" FIXTURES_REQUIRED small_model
                                  LABELS "unit")
endif()

# The pipeline is DDS-free: a program linking only pointact::pipeline (every symbol kept, no --as-needed)
# has no Cyclone DDS library among its NEEDED entries and no dds_* symbol.
add_executable(pipeline_link_probe pipeline_link_probe.cpp)
target_link_libraries(pipeline_link_probe PRIVATE pointact::pipeline pointact_warnings)
target_link_options(pipeline_link_probe PRIVATE -Wl,--no-as-needed)
add_test(NAME pipeline_links_no_dds
         COMMAND ${CMAKE_COMMAND} -DBINARY=$<TARGET_FILE:pipeline_link_probe> -DREADELF=${CMAKE_READELF}
                 -DNM=${CMAKE_NM} -DFORBIDDEN=ddsc -DFORBIDDEN_SYMBOLS=^dds_
                 -P ${PROJECT_SOURCE_DIR}/tests/check_links_without.cmake)
