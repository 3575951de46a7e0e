# DDS Security on loopback (domains 98–100), host only: pointact-security's files, pointactd --check's
# refusals, and issue 16's attacks against pointactd with security on (security_test.sh). The secure
# rig demo (authorised peers end to end) is in tests/bench.
if(CMAKE_CROSSCOMPILING)
  return()
endif()
add_executable(secure_peer secure_peer.cpp)
target_link_libraries(secure_peer PRIVATE pointact::dds pointact::pipeline pointact_warnings)
set(_run ${CMAKE_CURRENT_SOURCE_DIR}/security_test.sh)
set(_dir ${CMAKE_CURRENT_BINARY_DIR}/work)
file(MAKE_DIRECTORY ${_dir})
set(_args ${_dir} $<TARGET_FILE:pointactd> $<TARGET_FILE:secure_peer> ${PROJECT_SOURCE_DIR}/deploy/security/pointact-security
          ${CMAKE_BINARY_DIR}/tests/runtime/small_model.safetensors
          ${PROJECT_SOURCE_DIR}/tests/firmware/data/calibration_good.yaml)
add_test(NAME dds_security_setup COMMAND ${_run} setup ${_args})
set_tests_properties(dds_security_setup PROPERTIES FIXTURES_SETUP dds_security LABELS "security")
foreach(_case check-ok check-refusals attacks)
  add_test(NAME dds_security_${_case} COMMAND ${_run} ${_case} ${_args})
  set_tests_properties(dds_security_${_case} PROPERTIES FIXTURES_REQUIRED "dds_security;small_model"
                       LABELS "security;integration" TIMEOUT 120)
endforeach()
set_tests_properties(dds_security_attacks PROPERTIES RUN_SERIAL TRUE)
