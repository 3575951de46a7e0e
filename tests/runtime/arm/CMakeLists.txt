pointact_test(arm_test SOURCES executor_test.cpp arm_config_test.cpp DEPS pointact::arm)
target_compile_definitions(arm_test PRIVATE POINTACT_ARM_EXAMPLE_CONFIG="${PROJECT_SOURCE_DIR}/firmware/pointact-arm/pointact-arm.yaml")

# Real DDS on loopback in real time (domains 82–83): the chunk writer killed with SIGKILL, the arm leaving.
add_executable(arm_fault_test arm_fault_test.cpp)
target_link_libraries(arm_fault_test PRIVATE pointact::arm GTest::gtest GTest::gtest_main pointact_warnings)
gtest_discover_tests(arm_fault_test DISCOVERY_MODE PRE_TEST PROPERTIES LABELS "integration" RUN_SERIAL TRUE)
