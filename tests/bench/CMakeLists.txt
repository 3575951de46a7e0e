# The rig: headless rendering, geometric truth of the oracle grounding, the depth noise model, the arm
# simulator, and a short run of the demo scenario against the real pointactd.
if(POINTACT_BUILD_RIG)
  add_executable(rig_test rig_test.cpp)
  target_link_libraries(rig_test PRIVATE pointact::rig pointact::geometry GTest::gtest GTest::gtest_main pointact_warnings)
  gtest_discover_tests(rig_test DISCOVERY_MODE PRE_TEST PROPERTIES LABELS "rig")
  add_test(NAME rig_demo_short
           COMMAND $<TARGET_FILE:pointact-rig> demo --short --servo --check --pointactd $<TARGET_FILE:pointactd>
                   --pointact-vlm $<TARGET_FILE:pointact-vlm>
                   --model ${CMAKE_BINARY_DIR}/tests/runtime/small_model.safetensors
                   --out ${CMAKE_CURRENT_BINARY_DIR}/demo_short --domain 91)
  set_tests_properties(rig_demo_short PROPERTIES FIXTURES_REQUIRED small_model LABELS "rig;integration" RUN_SERIAL TRUE
                       TIMEOUT 300)
  # The same with a π0.5 device model: the rig's backbone sends per-layer prefix K/V, pointactd runs the
  # expert (tests/runtime/CMakeLists.txt makes the model).
  add_test(NAME rig_demo_short_pi05
           COMMAND $<TARGET_FILE:pointact-rig> demo --short --servo --check --pointactd $<TARGET_FILE:pointactd>
                   --pointact-vlm $<TARGET_FILE:pointact-vlm>
                   --model ${CMAKE_BINARY_DIR}/tests/runtime/pi05_small_model.safetensors
                   --out ${CMAKE_CURRENT_BINARY_DIR}/demo_short_pi05 --domain 88)
  set_tests_properties(rig_demo_short_pi05 PROPERTIES FIXTURES_REQUIRED pi05_small_model LABELS "rig;integration"
                       RUN_SERIAL TRUE TIMEOUT 300 PASS_REGULAR_EXPRESSION "pi0.5 expert.*checks passed")
  # The same with DDS Security on every participant (roles rig, pointactd, vlm-bridge): authorised
  # peers work end to end (tests/runtime/dds_security writes the files).
  # Its exit status decides (demo --check), and the report must say security was on.
  add_test(NAME rig_demo_short_secure
           COMMAND sh -c "\"$1\" demo --short --servo --check --pointactd \"$2\" --pointact-vlm \"$3\" --model \"$4\" \
--out \"$5\" --domain 101 --security \"$6\" > \"$5.log\" 2>&1; rc=$?; cat \"$5.log\"; \
grep -q 'DDS Security on' \"$5.log\" || { echo 'the demo did not run with DDS Security'; exit 1; }; exit $rc"
                   _ $<TARGET_FILE:pointact-rig> $<TARGET_FILE:pointactd> $<TARGET_FILE:pointact-vlm>
                   ${CMAKE_BINARY_DIR}/tests/runtime/small_model.safetensors ${CMAKE_CURRENT_BINARY_DIR}/demo_short_secure
                   ${CMAKE_BINARY_DIR}/tests/runtime/dds_security/work/sec)
  set_tests_properties(rig_demo_short_secure PROPERTIES FIXTURES_REQUIRED "small_model;dds_security"
                       LABELS "rig;integration;security" RUN_SERIAL TRUE TIMEOUT 300)
  # The soak under faults for 2 minutes (bench/soak.sh runs it for longer): no chunk lost, a reason for
  # every hold, the peak resident memory of pointactd's last 30 s within 2 MiB of its first 30 s after
  # warm-up, every fault landed and recovered from. Not serial: it shares the machine with the other tests, as a robot computer is shared.
  # Under ASan the allocator's quarantine keeps freed memory resident (Cyclone allocates per sample), so
  # growth there measures ASan, not pointactd: the sanitizer build checks everything but the memory
  # bound, which the release build checks (scripts/test.sh runs this test in both).
  if(POINTACT_SANITIZE)
    set(_soak_rss --rss-growth-kib 1000000)
  else()
    set(_soak_rss --rss-growth-kib 2048)
  endif()
  add_test(NAME rig_soak_2min
           COMMAND $<TARGET_FILE:pointact-rig> soak --minutes 2 --check --pointactd $<TARGET_FILE:pointactd>
                   --pointact-vlm $<TARGET_FILE:pointact-vlm>
                   --model ${CMAKE_BINARY_DIR}/tests/runtime/small_model.safetensors
                   --out ${CMAKE_CURRENT_BINARY_DIR}/soak_2min --domain 96 ${_soak_rss})
  # COST: started first, so that its two minutes overlap the rest of the suite rather than end it.
  set_tests_properties(rig_soak_2min PROPERTIES FIXTURES_REQUIRED small_model LABELS "rig;integration;soak" TIMEOUT 400
                       COST 1000)
endif()

# The rig writes a replay folder that pointactd accepts (calibration, frames.csv, 16-bit depth PNGs).
if(POINTACT_BUILD_RIG)
  set(_replay ${CMAKE_CURRENT_BINARY_DIR}/rig_replay)
  add_test(NAME rig_render_replay_folder
           COMMAND $<TARGET_FILE:pointact-rig> render --out ${_replay} --frames 3 --noise)
  set_tests_properties(rig_render_replay_folder PROPERTIES FIXTURES_SETUP rig_replay LABELS "rig")
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/rig_replay.yaml
       "model:\n  path: ${CMAKE_BINARY_DIR}/tests/runtime/small_model.safetensors\n  threads: 1\n"
       "calibration: ${_replay}/calibration.yaml\ndds:\n  domain: 92\nsensor:\n  source: replay\n  replay:\n    folder: ${_replay}\n")
  add_test(NAME pointactd_check_rig_replay_folder
           COMMAND ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:pointactd>|--config|${CMAKE_CURRENT_BINARY_DIR}/rig_replay.yaml|--check"
                   -DEXPECT_RC=0 "-DEXPECT_REGEX=sensor: replay of .*rig_replay \\(3 frames, 640x480.*check passed"
                   -P ${PROJECT_SOURCE_DIR}/tests/firmware/run_and_check.cmake)
  set_tests_properties(pointactd_check_rig_replay_folder PROPERTIES FIXTURES_REQUIRED "rig_replay;small_model" LABELS "rig")
endif()

# pointact-bench on the scaled-down fixture: every subcommand runs and writes a complete, self-consistent
# report (floors recomputed from the report's own counts), compare_report.py and the chart accept it, and
# bad arguments are refused. No timing is judged. Host only (the checks run in Debian's Python).
if(NOT CMAKE_CROSSCOMPILING)
  set(_b ${CMAKE_CURRENT_BINARY_DIR}/bench_smoke)
  set(_fx ${CMAKE_BINARY_DIR}/tests/models/fixture_small)
  set(_chk /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_bench_reports.py)
  file(MAKE_DIRECTORY ${_b}/io)
  add_test(NAME pointact_bench_head
           COMMAND $<TARGET_FILE:pointact-bench> head --checkpoint ${_fx} --embodiment 1 --vl-tokens 20 --chunks 3
                   --threads 1,2 --profile 1 --json ${_b}/head.json --markdown ${_b}/head.md --save-io ${_b}/io)
  add_test(NAME pointact_bench_pipeline
           COMMAND $<TARGET_FILE:pointact-bench> pipeline --checkpoint ${_fx} --embodiment 1 --vl-tokens 20
                   --precision int8 --threads 1,2 --ticks 20 --json ${_b}/pipeline.json)
  add_test(NAME pointact_bench_memory
           COMMAND $<TARGET_FILE:pointact-bench> memory --checkpoint ${_fx} --embodiment 1 --vl-tokens 20
                   --threads 1 --json ${_b}/memory.json)
  set_tests_properties(pointact_bench_head pointact_bench_pipeline pointact_bench_memory PROPERTIES
                       FIXTURES_REQUIRED head_fixture FIXTURES_SETUP bench_reports LABELS "bench" RUN_SERIAL TRUE)
  add_test(NAME pointact_bench_head_report
           COMMAND ${_chk} head ${_b}/head.json --threads 1,2 --precisions int8,fp32 --chunks 3 --profile 1)
  add_test(NAME pointact_bench_pipeline_report COMMAND ${_chk} pipeline ${_b}/pipeline.json --threads 1,2)
  add_test(NAME pointact_bench_memory_report COMMAND ${_chk} memory ${_b}/memory.json)
  set_tests_properties(pointact_bench_head_report pointact_bench_pipeline_report pointact_bench_memory_report
                       PROPERTIES FIXTURES_REQUIRED bench_reports LABELS "bench")
  if(POINTACT_BUILD_RIG)
    add_test(NAME pointact_bench_compare_report_and_chart
             COMMAND ${CMAKE_COMMAND} -E chdir ${_b} sh -c
                     "/usr/bin/python3 ${PROJECT_SOURCE_DIR}/bench/compare_report.py . && $<TARGET_FILE:pointact-bench-chart> compare.json compare.png && test -s compare.md && test -s compare.png")
    set_tests_properties(pointact_bench_compare_report_and_chart PROPERTIES FIXTURES_REQUIRED bench_reports LABELS "bench")
  endif()
  # Rounds merged by their median, floors from the best probe figures of all rounds, the fastest PyTorch
  # configuration of each precision (any thread count up to the row's) named. Reports of known content.
  add_test(NAME pointact_bench_compare_merges_rounds_and_picks_the_fastest_peer
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_compare_merge.py
                   ${PROJECT_SOURCE_DIR}/bench/compare_report.py ${CMAKE_CURRENT_BINARY_DIR}/compare_merge)
  set_tests_properties(pointact_bench_compare_merges_rounds_and_picks_the_fastest_peer PROPERTIES LABELS "bench")
  add_test(NAME pointact_bench_rejects_bad_counts
           COMMAND ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:pointact-bench>|head|--checkpoint|${_fx}|--chunks|0"
                   -DEXPECT_RC=2 "-DEXPECT_REGEX=--chunks: expected an integer in \\[1, 1000000\\], found '0'"
                   -P ${PROJECT_SOURCE_DIR}/tests/firmware/run_and_check.cmake)
  add_test(NAME pointact_bench_rejects_missing_model
           COMMAND ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:pointact-bench>|head|--checkpoint|${_b}/absent|--embodiment|1"
                   -DEXPECT_RC=1 "-DEXPECT_REGEX=pointact-bench head: .*absent"
                   -P ${PROJECT_SOURCE_DIR}/tests/firmware/run_and_check.cmake)
  add_test(NAME pointact_bench_rejects_unknown_precision
           COMMAND ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:pointact-bench>|pipeline|--checkpoint|${_fx}|--precision|int4"
                   -DEXPECT_RC=2 "-DEXPECT_REGEX=--precision takes int8 and/or fp32, not 'int4'"
                   -P ${PROJECT_SOURCE_DIR}/tests/firmware/run_and_check.cmake)
  set_tests_properties(pointact_bench_rejects_bad_counts pointact_bench_rejects_missing_model
                       pointact_bench_rejects_unknown_precision PROPERTIES LABELS "bench")
endif()

# The demo policy (issue 13): a few demonstrations collected, a few dozen training steps, the checkpoint
# converted; the trained PyTorch model and pointact agree on recorded steps, pointactd's pipeline
# recomputes every recorded d, one closed-loop episode runs end to end through pointactd (lockstep),
# and the committed +spatial checkpoint succeeds in at least 16 of 20 fixed in-distribution episodes
# (issue 13's 8 of 10, on twice the sample).
# Lockstep: nothing here depends on the machine's speed. Host only (the trainer is Debian's torch).
if(POINTACT_BUILD_RIG AND NOT CMAKE_CROSSCOMPILING)
  set(_dp ${CMAKE_CURRENT_BINARY_DIR}/demo_policy)
  set(_conv $<TARGET_FILE:pointact-convert>)
  add_test(NAME demo_policy_collect
           COMMAND $<TARGET_FILE:pointact-rig> collect --out ${_dp}/data --episodes 3 --save-depth --seed 1)
  set_tests_properties(demo_policy_collect PROPERTIES FIXTURES_SETUP demo_policy_data LABELS "rig;train")
  add_test(NAME demo_policy_train
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/models/train/train.py --data ${_dp}/data --out ${_dp}/ckpt
                   --variant spatial --steps 40 --log-every 10)
  set_tests_properties(demo_policy_train PROPERTIES FIXTURES_REQUIRED demo_policy_data FIXTURES_SETUP demo_policy_ckpt
                       LABELS "train" TIMEOUT 300)
  add_test(NAME demo_policy_convert
           COMMAND sh -c "\"$1\" convert --checkpoint \"$2\" --embodiment new_embodiment --precision fp32 --out \"$3/model_fp32.safetensors\" && \"$1\" convert --checkpoint \"$2\" --embodiment new_embodiment --precision int8 --out \"$3/model_int8.safetensors\""
                   _ ${_conv} ${_dp}/ckpt ${_dp})
  set_tests_properties(demo_policy_convert PROPERTIES FIXTURES_REQUIRED demo_policy_ckpt FIXTURES_SETUP demo_policy_model
                       LABELS "train")
  add_test(NAME demo_policy_torch_and_pointact_chunks_agree
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/models/train/check_agreement.py --checkpoint ${_dp}/ckpt
                   --model ${_dp}/model_fp32.safetensors --data ${_dp}/data --convert ${_conv} --steps 4
                   --tolerance 1e-4 --work ${_dp})
  set_tests_properties(demo_policy_torch_and_pointact_chunks_agree PROPERTIES
                       FIXTURES_REQUIRED "demo_policy_ckpt;demo_policy_model;demo_policy_data" LABELS "train")
  add_executable(collect_agreement_test collect_agreement_test.cpp)
  target_link_libraries(collect_agreement_test PRIVATE pointact::rig pointact::pipeline pointact::models pointact::sensors
                        GTest::gtest GTest::gtest_main pointact_warnings)
  add_test(NAME demo_policy_pipeline_recomputes_recorded_d COMMAND collect_agreement_test)
  set_tests_properties(demo_policy_pipeline_recomputes_recorded_d PROPERTIES
                       FIXTURES_REQUIRED "demo_policy_data;demo_policy_model" LABELS "rig;train"
                       ENVIRONMENT "POINTACT_DEMO_DATA=${_dp}/data;POINTACT_DEMO_MODEL=${_dp}/model_fp32.safetensors")
  add_test(NAME demo_policy_closed_loop_smoke
           COMMAND $<TARGET_FILE:pointact-rig> eval --pointactd $<TARGET_FILE:pointactd>
                   --pointact-vlm $<TARGET_FILE:pointact-vlm> --model-variant smoke=${_dp}/model_int8.safetensors
                   --episodes 1 --conditions in_distribution --out ${_dp}/eval --domain 110)
  # Its exit status decides: eval fails when pointactd does not answer a tick or an episode gets no grounding.
  set_tests_properties(demo_policy_closed_loop_smoke PROPERTIES FIXTURES_REQUIRED demo_policy_model
                       LABELS "rig;train;integration" TIMEOUT 300)
  # The regression runs in the optimised build (scripts/test.sh's release step): twenty lockstep episodes
  # take ~20 s there and minutes under ASan, and lockstep makes the outcome the same on either.
endif()
if(POINTACT_BUILD_RIG AND NOT CMAKE_CROSSCOMPILING AND NOT POINTACT_SANITIZE)
  set(_dp ${CMAKE_CURRENT_BINARY_DIR}/demo_policy)
  add_test(NAME demo_policy_committed_spatial_succeeds_16_of_20
           COMMAND $<TARGET_FILE:pointact-rig> eval --pointactd $<TARGET_FILE:pointactd>
                   --pointact-vlm $<TARGET_FILE:pointact-vlm> --pointact-convert $<TARGET_FILE:pointact-convert>
                   --variant spatial=${PROJECT_SOURCE_DIR}/models/train/checkpoints/spatial --episodes 20
                   --conditions in_distribution --check-min-success 0.8 --out ${_dp}/regression --domain 112)
  set_tests_properties(demo_policy_committed_spatial_succeeds_16_of_20 PROPERTIES LABELS "rig;train;integration"
                       TIMEOUT 900)
endif()

# The trainer is deterministic for a seed (one thread): the same data, seed and steps give the same bytes.
if(POINTACT_BUILD_RIG AND NOT CMAKE_CROSSCOMPILING)
  set(_dp ${CMAKE_CURRENT_BINARY_DIR}/demo_policy)
  set(_train /usr/bin/python3 ${PROJECT_SOURCE_DIR}/models/train/train.py --data ${_dp}/data --variant spatial
             --steps 20 --log-every 10 --seed 3)
  add_test(NAME demo_policy_training_is_deterministic_for_a_seed
           COMMAND sh -c "$* --out \"$0/det_a\" >/dev/null && $* --out \"$0/det_b\" >/dev/null && cmp \"$0/det_a/model.safetensors\" \"$0/det_b/model.safetensors\""
                   ${_dp} ${_train})
  set_tests_properties(demo_policy_training_is_deterministic_for_a_seed PROPERTIES FIXTURES_REQUIRED demo_policy_data
                       LABELS "train" TIMEOUT 300)
endif()
