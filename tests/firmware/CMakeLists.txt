# Tests of the pointactd binary as shipped: its command line, its dynamic dependencies, and the
# self-contained install tree. In cross builds every run goes through CMAKE_CROSSCOMPILING_EMULATOR.
set(_emu ${CMAKE_CROSSCOMPILING_EMULATOR})
string(REPLACE ";" "|" _emu_arg "${_emu}")

function(pointactd_cli_test name rc regex)
  add_test(NAME ${name}
           COMMAND ${CMAKE_COMMAND} "-DCMD=${_emu_arg}|$<TARGET_FILE:pointactd>|${ARGN}"
                   -DEXPECT_RC=${rc} "-DEXPECT_REGEX=${regex}" -P ${CMAKE_CURRENT_SOURCE_DIR}/run_and_check.cmake)
  set_tests_properties(${name} PROPERTIES LABELS "firmware")
endfunction()

set(_data ${CMAKE_CURRENT_SOURCE_DIR}/data)
pointactd_cli_test(pointactd_version 0 "pointactd ${PROJECT_VERSION} \\(git [^)]+\\) (x86-64|aarch64), Cyclone DDS 0\\.10" --version)
pointactd_cli_test(pointactd_help 0 "Usage: pointactd.*--self-check" --help)
pointactd_cli_test(pointactd_unknown_option 2 "unknown option '--frobnicate'" --frobnicate)
pointactd_cli_test(pointactd_missing_value 2 "--calibration needs a value" --self-check --calibration)
pointactd_cli_test(pointactd_bad_domain 2 "--dds-domain: expected an integer in \\[0, 232\\], found .999." --self-check --dds-domain 999)
pointactd_cli_test(pointactd_non_numeric_domain 2 "--dds-domain: expected an integer in \\[0, 232\\], found .abc." --self-check --dds-domain abc)
pointactd_cli_test(pointactd_self_check 0 "round trip brown_conrady.*lift of a tilted plane.*dds: ok.*self-check passed"
                   --self-check --dds-domain 71)
pointactd_cli_test(pointactd_self_check_good_calibration 0 "calibration: ok .*d435_front.*self-check passed"
                   --self-check --dds-domain 72 --calibration ${_data}/calibration_good.yaml)
pointactd_cli_test(pointactd_self_check_bad_calibration 1
                   "calibration: FAIL .*calibration_negative_fx.yaml:6: field 'color.fx': expected a positive number.*self-check FAILED"
                   --self-check --dds-domain 73 --calibration ${_data}/calibration_negative_fx.yaml)
pointactd_cli_test(pointactd_self_check_missing_calibration 1 "calibration: FAIL .*no_such_file.yaml: cannot open"
                   --self-check --dds-domain 74 --calibration ${_data}/no_such_file.yaml)

# The on-robot binary carries no converter code (models/convert: checkpoint conversion, statistics
# re-emission, SHA-256, progress): nothing from namespace pointact::convert, nor the hash's symbols.
add_test(NAME pointactd_has_no_converter_code
         COMMAND ${CMAKE_COMMAND} -DBINARY=$<TARGET_FILE:pointactd> -DNM=${CMAKE_NM} -DREADELF=${CMAKE_READELF}
                 "-DFORBIDDEN_SYMBOLS=8pointact7convert|Sha256|convert_checkpoint"
                 -P ${PROJECT_SOURCE_DIR}/tests/check_links_without.cmake)
set_tests_properties(pointactd_has_no_converter_code PROPERTIES LABELS "firmware")

if(POINTACT_STATIC_FIRMWARE)
  add_test(NAME pointactd_needed_allowlist
           COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:pointactd> -DREADELF=${CMAKE_READELF}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/check_needed.cmake)
  add_test(NAME pointactd_install_tree
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR}
                   -DPREFIX=${CMAKE_CURRENT_BINARY_DIR}/install-tree -DREADELF=${CMAKE_READELF}
                   -DCROSS=${CMAKE_CROSSCOMPILING} -DMULTIARCH=${POINTACT_MULTIARCH}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/check_install_tree.cmake)
  set_tests_properties(pointactd_needed_allowlist pointactd_install_tree PROPERTIES LABELS "firmware")
endif()

# pointactd --config FILE --check: exit 1 naming the problem on a broken config, a missing model and a
# malformed calibration; exit 0 with a summary on good inputs (the generated fixture device model).
set(_cfg ${CMAKE_CURRENT_BINARY_DIR}/check_configs)
set(_node_model ${CMAKE_BINARY_DIR}/tests/runtime/small_model.safetensors)
file(WRITE ${_cfg}/broken.yaml "model:\n  path: m.safetensors\ncalibration: ${_data}/calibration_good.yaml\ncontrol:\n  rate_hz: fast\n")
file(WRITE ${_cfg}/unknown_key.yaml "model:\n  path: m.safetensors\n  treads: 2\ncalibration: ${_data}/calibration_good.yaml\n")
file(WRITE ${_cfg}/missing_model.yaml "model:\n  path: ${_cfg}/no_such_model.safetensors\ncalibration: ${_data}/calibration_good.yaml\n")
file(WRITE ${_cfg}/bad_calibration.yaml "model:\n  path: ${_node_model}\ncalibration: ${_data}/calibration_negative_fx.yaml\n")
file(WRITE ${_cfg}/good.yaml "model:\n  path: ${_node_model}\n  threads: 1\ncalibration: ${_data}/calibration_good.yaml\ndds:\n  domain: 77\n")
pointactd_cli_test(pointactd_check_broken_config 1 "config: .*broken.yaml:5: field 'control.rate_hz'" --config ${_cfg}/broken.yaml --check)
pointactd_cli_test(pointactd_check_unknown_key 1 "unknown_key.yaml.*model.treads" --config ${_cfg}/unknown_key.yaml --check)
pointactd_cli_test(pointactd_check_missing_model 1 "no_such_model.safetensors" --config ${_cfg}/missing_model.yaml --check)
pointactd_cli_test(pointactd_check_bad_calibration 1 "calibration_negative_fx.yaml:6: field 'color.fx'"
                   --config ${_cfg}/bad_calibration.yaml --check)
pointactd_cli_test(pointactd_check_missing_config 1 "no_such_config.yaml" --config ${_cfg}/no_such_config.yaml --check)
pointactd_cli_test(pointactd_check_without_config 2 "--check needs --config" --check)
if(NOT CMAKE_CROSSCOMPILING)
  pointactd_cli_test(pointactd_check_good 0 "calibration: .*model: .*int8.*horizon 6.*dds: domain 77.*check passed"
                     --config ${_cfg}/good.yaml --check)
  set_tests_properties(pointactd_check_good PROPERTIES FIXTURES_REQUIRED small_model)
endif()

# pointact-arm's command line: help, a good and a broken config, unknown options.
function(pointact_arm_cli_test name rc regex)
  add_test(NAME ${name}
           COMMAND ${CMAKE_COMMAND} "-DCMD=${_emu_arg}|$<TARGET_FILE:pointact-arm>|${ARGN}"
                   -DEXPECT_RC=${rc} "-DEXPECT_REGEX=${regex}" -P ${CMAKE_CURRENT_SOURCE_DIR}/run_and_check.cmake)
  set_tests_properties(${name} PROPERTIES LABELS "firmware")
endfunction()
set(_arm_example ${PROJECT_SOURCE_DIR}/firmware/pointact-arm/pointact-arm.yaml)
file(WRITE ${_cfg}/arm_bad_rate.yaml "executor:\n  rate_hz: 5000\n")
file(WRITE ${_cfg}/arm_unknown_key.yaml "executor:\n  watchdog: 300\n")
pointact_arm_cli_test(pointact_arm_help 0 "Usage: pointact-arm --config FILE.*--duration-s" --help)
pointact_arm_cli_test(pointact_arm_without_config 2 "--config is required" --check)
pointact_arm_cli_test(pointact_arm_unknown_option 2 "unknown option '--frobnicate'" --frobnicate)
pointact_arm_cli_test(pointact_arm_check_example 0 "500 Hz, blend crossfade.*watchdog 300 ms.*check passed"
                      --config ${_arm_example} --check)
pointact_arm_cli_test(pointact_arm_check_bad_rate 1 "arm_bad_rate.yaml:2: field 'executor.rate_hz'"
                      --config ${_cfg}/arm_bad_rate.yaml --check)
pointact_arm_cli_test(pointact_arm_check_unknown_key 1 "executor.watchdog" --config ${_cfg}/arm_unknown_key.yaml --check)
# A short run with nothing publishing: it starts, paces, and stops by itself with a summary.
pointact_arm_cli_test(pointact_arm_runs_and_stops 0 "\"period_us\".*\"final_state\": \"no_pose\""
                      --config ${_arm_example} --dds-domain 84 --duration-s 0.5)

# pointactd's service side: systemd notify, the progress watchdog, the health gate's filter.
pointact_test(sd_notify_test SOURCES sd_notify_test.cpp DEPS pointactd_service)
