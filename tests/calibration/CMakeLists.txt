# pointact-calib: the library against rendered ground truth, and the tool end to end (synth → intrinsics
# → handeye → pointactd --check; lift; camera_info; bad inputs).
if(TARGET pointact-calib)
  pointact_test(calibration_test SOURCES calibration_test.cpp DEPS pointact::calibration pointact::geometry)
  set(_c $<TARGET_FILE:pointact-calib>)
  set(_d ${CMAKE_CURRENT_BINARY_DIR}/calib_cli)
  set(_b charuco:8x6:0.03:0.022)
  set(_chk ${PROJECT_SOURCE_DIR}/tests/firmware/run_and_check.cmake)
  add_test(NAME calib_cli_synth_intrinsics COMMAND ${_c} synth intrinsics --board chessboard:9x7:0.025 --out ${_d}/intr --count 12)
  add_test(NAME calib_cli_synth_eye_to_hand COMMAND ${_c} synth eye-to-hand --board ${_b} --out ${_d}/e2h --count 12
                                                     --robot-noise 0.5,0.05)
  set_tests_properties(calib_cli_synth_intrinsics calib_cli_synth_eye_to_hand PROPERTIES FIXTURES_SETUP calib_data
                       LABELS "calibration")
  add_test(NAME calib_cli_intrinsics
           COMMAND ${CMAKE_COMMAND} "-DCMD=${_c}|intrinsics|--board|chessboard:9x7:0.025|--images|${_d}/intr|--calib|${_d}/intr_calib.yaml|--camera-info|${_d}/ci.yaml"
                   -DEXPECT_RC=0 "-DEXPECT_REGEX=RMS reprojection error 0\\.0[0-9]+ px.*wrote .*intr_calib.yaml.*intrinsics.png" -P ${_chk})
  add_test(NAME calib_cli_handeye
           COMMAND ${CMAKE_COMMAND} "-DCMD=${_c}|handeye|--setup|eye-to-hand|--board|${_b}|--poses|${_d}/e2h/poses.csv|--calib|${_d}/e2h/calibration.yaml"
                   -DEXPECT_RC=0 "-DEXPECT_REGEX=PARK .*TSAI .*ANDREFF .*T_base_cam = t \\(1\\.3[45][0-9]*, -?0\\.00[0-9]*, 0\\.5[45].*updated" -P ${_chk})
  set_tests_properties(calib_cli_intrinsics calib_cli_handeye PROPERTIES FIXTURES_REQUIRED calib_data
                       FIXTURES_SETUP calib_results LABELS "calibration")
  # pointactd accepts the file pointact-calib wrote.
  file(WRITE ${_d}/pointactd.yaml "model:\n  path: ${CMAKE_BINARY_DIR}/tests/runtime/small_model.safetensors\n  threads: 1\n"
       "calibration: ${_d}/e2h/calibration.yaml\ndds:\n  domain: 93\n")
  add_test(NAME calib_cli_pointactd_check_accepts_result
           COMMAND ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:pointactd>|--config|${_d}/pointactd.yaml|--check"
                   -DEXPECT_RC=0 "-DEXPECT_REGEX=handeye_eye_to_hand_park_refined.*check passed" -P ${_chk})
  set_tests_properties(calib_cli_pointactd_check_accepts_result PROPERTIES FIXTURES_REQUIRED "calib_results;small_model"
                       LABELS "calibration")
  add_test(NAME calib_cli_rejects_nan_pose
           COMMAND ${CMAKE_COMMAND} -DPOSES=${_d}/nan_poses.csv "-DCMD=${_c}|handeye|--setup|eye-to-hand|--board|${_b}|--poses|${_d}/nan_poses.csv|--calib|${_d}/e2h/calibration.yaml"
                   -DEXPECT_RC=1 "-DEXPECT_REGEX=nan_poses.csv:2: field 2 is nan" -P ${CMAKE_CURRENT_SOURCE_DIR}/write_nan_poses_and_check.cmake)
  add_test(NAME calib_cli_handeye_refuses_a_chessboard
           COMMAND ${CMAKE_COMMAND} "-DCMD=${_c}|handeye|--setup|eye-to-hand|--board|chessboard:9x7:0.025|--poses|p.csv|--calib|c.yaml"
                   -DEXPECT_RC=2 "-DEXPECT_REGEX=hand-eye needs a ChArUco board" -P ${_chk})
  set_tests_properties(calib_cli_handeye_refuses_a_chessboard PROPERTIES LABELS "calibration")
  add_test(NAME calib_cli_rejects_unknown_option
           COMMAND ${CMAKE_COMMAND} "-DCMD=${_c}|lift|--calib|x.yaml|--depth|d.png|--pixle|1,2"
                   -DEXPECT_RC=2 "-DEXPECT_REGEX=unknown option '--pixle'" -P ${_chk})
  set_tests_properties(calib_cli_rejects_nan_pose PROPERTIES FIXTURES_REQUIRED calib_results LABELS "calibration")
  set_tests_properties(calib_cli_rejects_unknown_option PROPERTIES LABELS "calibration")
  # lift: a point on the board (the optical axis always hits it in these datasets), zero depth off it,
  # and a pixel outside the image.
  foreach(_case "314,238|0|p_base_m = \\(" "20,20|1|no point at \\(20\\.0, 20\\.0\\): no_valid_depth" "700,10|1|no point at \\(700\\.0, 10\\.0\\): outside_image")
    string(REPLACE "|" ";" _parts "${_case}")
    list(GET _parts 0 _px)
    list(GET _parts 1 _rc)
    list(GET _parts 2 _re)
    string(REPLACE "," "_" _name "${_px}")
    add_test(NAME calib_cli_lift_${_name}
             COMMAND ${CMAKE_COMMAND} "-DCMD=${_c}|lift|--calib|${_d}/e2h/calibration.yaml|--depth|${_d}/e2h/depth_000.png|--pixel|${_px}"
                     -DEXPECT_RC=${_rc} "-DEXPECT_REGEX=${_re}" -P ${_chk})
    set_tests_properties(calib_cli_lift_${_name} PROPERTIES FIXTURES_REQUIRED calib_results LABELS "calibration")
  endforeach()
  add_test(NAME calib_cli_depthcheck
           COMMAND ${CMAKE_COMMAND} "-DCMD=${_c}|depthcheck|--calib|${_d}/e2h/calibration.yaml|--depth|${_d}/e2h/depth_000.png|--color|${_d}/e2h/pose_000.png|--board|${_b}"
                   -DEXPECT_RC=0 "-DEXPECT_REGEX=fill rate 100\\.0 %.*bias [-+]0\\.[0-9]+ mm" -P ${_chk})
  # camera_info out of the intrinsics run, into a new calibration file, and out again: byte-identical.
  add_test(NAME calib_cli_camera_info_round_trip
           COMMAND sh -c "rm -f ci_import.yaml && ${_c} camera-info --calib ci_import.yaml --import ci.yaml && ${_c} camera-info --calib ci_import.yaml --export ci_back.yaml && cmp ci.yaml ci_back.yaml"
           WORKING_DIRECTORY ${_d})
  # capture appends poses.csv sample by sample: a folder that already has one (another session's) is refused
  # before anything is captured, and the old file is left as it was.
  add_test(NAME calib_cli_capture_refuses_an_existing_poses_csv
           COMMAND sh -c "rm -rf cap_old && mkdir cap_old && echo old > cap_old/poses.csv && out=$(${_c} capture --calib ${PROJECT_SOURCE_DIR}/tests/firmware/data/calibration_good.yaml --out cap_old --count 1 --domain 93 2>&1); rc=$?; echo \"$out\"; test $rc -eq 1 && echo \"$out\" | grep -q 'cap_old/poses.csv exists: capture into a new folder' && test \"$(cat cap_old/poses.csv)\" = old"
           WORKING_DIRECTORY ${_d})
  set_tests_properties(calib_cli_capture_refuses_an_existing_poses_csv PROPERTIES FIXTURES_REQUIRED calib_data
                       LABELS "calibration")
  # capture against the rig's camera and arm on DDS: three synchronised samples in the handeye format.
  if(TARGET pointact-rig)
    add_test(NAME calib_cli_capture_from_the_rig
             COMMAND sh -c "rm -rf cap; $<TARGET_FILE:pointact-rig> serve --domain 94 --seconds 8 > serve.log & pid=$!; sleep 1; ${_c} capture --calib e2h/calibration.yaml --out cap --interval 0.3 --count 3 --domain 94 --profile loopback; rc=$?; kill $pid; wait $pid; test $rc -eq 0 && test -s cap/pose_002.png && test -s cap/depth_002.png && test $(wc -l < cap/poses.csv) -eq 4"
             WORKING_DIRECTORY ${_d})
    set_tests_properties(calib_cli_capture_from_the_rig PROPERTIES FIXTURES_REQUIRED calib_results LABELS "calibration;integration"
                         RUN_SERIAL TRUE TIMEOUT 60)
  endif()
  set_tests_properties(calib_cli_depthcheck calib_cli_camera_info_round_trip PROPERTIES FIXTURES_REQUIRED calib_results
                       LABELS "calibration")
endif()
