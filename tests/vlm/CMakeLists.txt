# pointact-vlm: its config, request/answer, retry policy and base64 (unit), the bridge against the rig's
# stand-in server over loopback DDS and HTTP (integration, domain 86), and its command line.
if(NOT TARGET pointact::vlm_bridge)
  return()
endif()
pointact_test(vlm_bridge_config_test SOURCES bridge_config_test.cpp DEPS pointact::vlm_bridge)
target_compile_definitions(vlm_bridge_config_test PRIVATE POINTACT_VLM_EXAMPLE_CONFIG="${PROJECT_SOURCE_DIR}/vlm/pointact-vlm.yaml")

if(TARGET pointact::rig_vlm_server)
  add_executable(vlm_bridge_test bridge_test.cpp)
  target_link_libraries(vlm_bridge_test PRIVATE pointact::vlm_bridge pointact::rig_vlm_server pointact::sensors
                        GTest::gtest GTest::gtest_main pointact_warnings)
  gtest_discover_tests(vlm_bridge_test DISCOVERY_MODE PRE_TEST PROPERTIES LABELS "integration" RUN_SERIAL TRUE)
endif()

function(pointact_vlm_cli_test name rc regex)
  add_test(NAME ${name}
           COMMAND ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:pointact-vlm>|${ARGN}" -DEXPECT_RC=${rc}
                   "-DEXPECT_REGEX=${regex}" -P ${PROJECT_SOURCE_DIR}/tests/firmware/run_and_check.cmake)
  set_tests_properties(${name} PROPERTIES LABELS "vlm")
endfunction()
set(_cfg ${CMAKE_CURRENT_BINARY_DIR}/configs)
set(_server "server:\n  url: http://127.0.0.1:9/v1/chat/completions\n  model: m\n  connect_timeout_ms: 300\n")
file(WRITE ${_cfg}/unreachable.yaml "${_server}")
file(WRITE ${_cfg}/unknown_format.yaml "${_server}format:\n  name: llava\n")
file(WRITE ${_cfg}/missing_key_file.yaml "${_server}  api_key_file: ${_cfg}/no_such_key\n")
pointact_vlm_cli_test(pointact_vlm_help 0 "Usage: pointact-vlm --config FILE.*never printed" --help)
pointact_vlm_cli_test(pointact_vlm_without_config 2 "--config is required" --check)
pointact_vlm_cli_test(pointact_vlm_unknown_option 2 "unknown option '--key'" --key)
pointact_vlm_cli_test(pointact_vlm_check_unreachable 1 "server: FAIL http://127.0.0.1:9/v1/models unreachable"
                      --config ${_cfg}/unreachable.yaml --check)
pointact_vlm_cli_test(pointact_vlm_check_unknown_format 1 "unknown_format.yaml:6: field 'format.name'"
                      --config ${_cfg}/unknown_format.yaml --check)
pointact_vlm_cli_test(pointact_vlm_check_missing_key_file 1 "api key: FAIL server.api_key_file: cannot read"
                      --config ${_cfg}/missing_key_file.yaml --check)
