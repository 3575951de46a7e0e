# Deployment: the systemd unit, pointactd's notify protocol, and pointact-flash end to end over ssh.
# Host-only (the flash tests log into this machine over ssh and run its firmware tree).
if(CMAKE_CROSSCOMPILING)
  return()
endif()
find_program(SYSTEMD_ANALYZE systemd-analyze)
find_program(SSHD sshd PATHS /usr/sbin)
find_package(Python3 COMPONENTS Interpreter REQUIRED)

# The unit as the .deb and as A/B releases ship it, with the binary path pointed at this build:
# systemd-analyze verify must print nothing (an unknown key is only a warning, so silence is the check).
file(READ ${POINTACT_UNIT_TEMPLATE} _tmpl)
set(POINTACT_UNIT_BIN "$<TARGET_FILE_DIR:pointactd>")
set(POINTACT_UNIT_CONFIG /etc/pointact/pointactd.yaml)
foreach(_flavour deb ab)
  set(POINTACT_UNIT_FLAVOUR "test (${_flavour})")
  if(_flavour STREQUAL "ab")
    set(POINTACT_UNIT_PRESTART "${POINTACT_AB_PRESTART}")
  else()
    set(POINTACT_UNIT_PRESTART "")
  endif()
  string(CONFIGURE "${_tmpl}" _rendered @ONLY)
  set(_unit ${CMAKE_CURRENT_BINARY_DIR}/${_flavour}/pointactd.service)
  file(GENERATE OUTPUT ${_unit} CONTENT "${_rendered}")
  if(SYSTEMD_ANALYZE)
    add_test(NAME deploy_unit_verifies_${_flavour}
             COMMAND sh -c "out=$(${SYSTEMD_ANALYZE} verify --man=no ${_unit} 2>&1); rc=$?; echo \"$out\"; \
[ $rc -eq 0 ] && [ -z \"$out\" ] && echo 'systemd-analyze verify: clean'")
    set_tests_properties(deploy_unit_verifies_${_flavour} PROPERTIES LABELS "deploy" PASS_REGULAR_EXPRESSION "verify: clean")
  endif()
endforeach()

set(_cfg ${CMAKE_CURRENT_BINARY_DIR}/notify.yaml)
file(WRITE ${_cfg} "model:\n  path: ${CMAKE_BINARY_DIR}/tests/runtime/small_model.safetensors\n  threads: 1\n"
                   "calibration: ${PROJECT_SOURCE_DIR}/tests/firmware/data/calibration_good.yaml\ndds:\n  domain: 95\n")
add_test(NAME deploy_pointactd_sd_notify
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_sd_notify.py $<TARGET_FILE:pointactd> ${_cfg})
set_tests_properties(deploy_pointactd_sd_notify PROPERTIES LABELS "deploy" FIXTURES_REQUIRED small_model)

# The flash tests bundle the install tree, which only the static firmware build makes self-contained.
if(SSHD AND POINTACT_STATIC_FIRMWARE)
  set(_work ${CMAKE_CURRENT_BINARY_DIR}/flash_work)
  set(_script ${CMAKE_CURRENT_SOURCE_DIR}/flash_test.sh)
  add_test(NAME flash_setup COMMAND ${_script} ${CMAKE_BINARY_DIR} ${_work} setup)
  add_test(NAME flash_cleanup COMMAND ${_script} ${CMAKE_BINARY_DIR} ${_work} cleanup)
  set_tests_properties(flash_setup PROPERTIES FIXTURES_SETUP flash FIXTURES_REQUIRED small_model LABELS "deploy")
  set_tests_properties(flash_cleanup PROPERTIES FIXTURES_CLEANUP flash LABELS "deploy")
  foreach(_case bundle_verify push_good push_tampered push_model_broken push_unhealthy push_interrupted push_no_ssh
              recover_after_reboot)
    add_test(NAME flash_${_case} COMMAND ${_script} ${CMAKE_BINARY_DIR} ${_work} ${_case})
    # One robot root and one DDS domain at a time: the health gate must see only its own pointactd.
    set_tests_properties(flash_${_case} PROPERTIES FIXTURES_REQUIRED flash RESOURCE_LOCK flash_robot LABELS "deploy"
                         TIMEOUT 120)
  endforeach()
else()
  message(STATUS "sshd not found: the pointact-flash tests are not built (scripts/deps.sh installs openssh-server)")
endif()
