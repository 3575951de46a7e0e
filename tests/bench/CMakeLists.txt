# The rig: headless rendering, geometric truth of the oracle grounding, the depth noise model, the arm
# simulator, and a short run of the demo scenario against the real pointactd.
if(POINTACT_BUILD_RIG)
  add_executable(rig_test rig_test.cpp)
  target_link_libraries(rig_test PRIVATE pointact::rig pointact::geometry GTest::gtest GTest::gtest_main pointact_warnings)
  gtest_discover_tests(rig_test DISCOVERY_MODE PRE_TEST PROPERTIES LABELS "rig")
  add_test(NAME rig_demo_short
           COMMAND $<TARGET_FILE:pointact-rig> demo --short --check --pointactd $<TARGET_FILE:pointactd>
                   --model ${CMAKE_BINARY_DIR}/tests/runtime/node/node_model.safetensors
                   --out ${CMAKE_CURRENT_BINARY_DIR}/demo_short --domain 91)
  set_tests_properties(rig_demo_short PROPERTIES FIXTURES_REQUIRED node_model LABELS "rig;integration" RUN_SERIAL TRUE
                       TIMEOUT 300)
endif()

# The rig writes a replay folder that pointactd accepts (calibration, frames.csv, 16-bit depth PNGs).
if(POINTACT_BUILD_RIG)
  set(_replay ${CMAKE_CURRENT_BINARY_DIR}/rig_replay)
  add_test(NAME rig_render_replay_folder
           COMMAND $<TARGET_FILE:pointact-rig> render --out ${_replay} --frames 3 --noise)
  set_tests_properties(rig_render_replay_folder PROPERTIES FIXTURES_SETUP rig_replay LABELS "rig")
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/rig_replay.yaml
       "model:\n  path: ${CMAKE_BINARY_DIR}/tests/runtime/node/node_model.safetensors\n  threads: 1\n"
       "calibration: ${_replay}/calibration.yaml\ndds:\n  domain: 92\nsensor:\n  source: replay\n  replay:\n    folder: ${_replay}\n")
  add_test(NAME pointactd_check_rig_replay_folder
           COMMAND ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:pointactd>|--config|${CMAKE_CURRENT_BINARY_DIR}/rig_replay.yaml|--check"
                   -DEXPECT_RC=0 "-DEXPECT_REGEX=sensor: replay of .*rig_replay \\(3 frames, 640x480.*check passed"
                   -P ${PROJECT_SOURCE_DIR}/tests/firmware/run_and_check.cmake)
  set_tests_properties(pointactd_check_rig_replay_folder PROPERTIES FIXTURES_REQUIRED "rig_replay;node_model" LABELS "rig")
endif()
