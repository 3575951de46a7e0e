pointact_test(models_test SOURCES safetensors_test.cpp device_model_test.cpp weight_store_test.cpp linear_test.cpp
              DEPS pointact::models)
# The weight store is internal to models/ (models/src/linear.h): tested white-box.
target_include_directories(models_test PRIVATE ${PROJECT_SOURCE_DIR}/models/src)

# Parity against the independent float64 NumPy reference (tests/models/reference_head.py), on the scaled-down
# fixture (4 blocks: both VL masks in use; 2 embodiments). Host only: the reference runs in Debian's Python.
if(NOT CMAKE_CROSSCOMPILING)
  set(_py /usr/bin/python3)
  set(_fx ${CMAKE_CURRENT_BINARY_DIR}/fixture_small)
  set(_fx_bf16 ${CMAKE_CURRENT_BINARY_DIR}/fixture_small_bf16)
  set(_ref ${CMAKE_CURRENT_SOURCE_DIR}/reference_head.py)
  add_test(NAME head_fixture_small
           COMMAND ${_py} ${PROJECT_SOURCE_DIR}/models/tools/make_fixture.py --size small --out ${_fx} --seed 3)
  add_test(NAME head_fixture_small_bf16
           COMMAND ${_py} ${PROJECT_SOURCE_DIR}/models/tools/make_fixture.py --size small --out ${_fx_bf16}
                   --seed 4 --dtype bf16)
  add_test(NAME head_inputs COMMAND ${_py} ${_ref} make-inputs --checkpoint ${_fx} --out ${_fx}/inputs.safetensors)
  add_test(NAME head_fixture_zero_fc2
           COMMAND ${_py} ${PROJECT_SOURCE_DIR}/models/tools/make_fixture.py --size small
                   --out ${CMAKE_CURRENT_BINARY_DIR}/fixture_zero_fc2 --seed 3 --spatial zero-fc2)
  add_test(NAME head_fixture_no_spatial
           COMMAND ${_py} ${PROJECT_SOURCE_DIR}/models/tools/make_fixture.py --size small
                   --out ${CMAKE_CURRENT_BINARY_DIR}/fixture_no_spatial --seed 3 --spatial none)
  set_tests_properties(head_fixture_small head_fixture_small_bf16 head_fixture_zero_fc2 head_fixture_no_spatial
                       PROPERTIES FIXTURES_SETUP head_fixture)
  add_executable(gr00t_head_test gr00t_head_test.cpp)
  target_link_libraries(gr00t_head_test PRIVATE pointact::convert pointact::models GTest::gtest GTest::gtest_main pointact_warnings)
  add_dependencies(gr00t_head_test pointact-convert)
  target_compile_definitions(gr00t_head_test PRIVATE POINTACT_CONVERT_PATH="$<TARGET_FILE:pointact-convert>")
  gtest_discover_tests(gr00t_head_test DISCOVERY_MODE PRE_TEST
                       PROPERTIES ENVIRONMENT "POINTACT_FIXTURE_DIR=${CMAKE_CURRENT_BINARY_DIR}"
                                  FIXTURES_REQUIRED head_fixture LABELS "models")
  set_tests_properties(head_inputs PROPERTIES FIXTURES_SETUP head_fixture DEPENDS head_fixture_small)
  # fp32 against float64: 1e-4 (issue 4). int8 (W8A8 + int8 weight-only AdaLN): 2e-2, the stated bound;
  # measured 0.8 % on this fixture.
  foreach(_case "0;${_fx};;1e-4" "1;${_fx};;1e-4" "1;${_fx_bf16};;1e-4" "1;${_fx};--no-spatial;1e-4"
                "0;${_fx};--int8;2e-2" "1;${_fx};--int8;2e-2")
    list(GET _case 0 _eid)
    list(GET _case 1 _dir)
    list(GET _case 2 _flag)
    list(GET _case 3 _tol)
    set(_ref_flag "")
    set(_run_flag "")
    if(_flag STREQUAL "--no-spatial")
      set(_ref_flag "--no-spatial")
      set(_run_flag "--no-spatial")
    elseif(_flag STREQUAL "--int8")
      set(_run_flag "--precision int8")
    endif()
    get_filename_component(_dname ${_dir} NAME)
    set(_name head_parity_${_dname}_e${_eid}${_flag})
    string(REPLACE "-" "_" _name "${_name}")
    set(_out ${CMAKE_CURRENT_BINARY_DIR}/${_name}.safetensors)
    add_test(NAME ${_name}
             COMMAND ${CMAKE_COMMAND} -E env
               sh -c "$<TARGET_FILE:pointact-convert> run --checkpoint ${_dir} --embodiment ${_eid} --inputs ${_fx}/inputs.safetensors --out ${_out} ${_run_flag} && ${_py} ${_ref} compare --checkpoint ${_dir} --inputs ${_fx}/inputs.safetensors --embodiment ${_eid} --actual ${_out} --tolerance ${_tol} ${_ref_flag}")
    set_tests_properties(${_name} PROPERTIES FIXTURES_REQUIRED head_fixture LABELS "models")
  endforeach()

  # Displacement semantics (method.md §1.3): the head sees only d = p_t − p_g. Two different point pairs
  # with the same (exactly representable) d, and d given directly, must give bit-identical chunks.
  set(_d 0.125 -0.25 0.5)
  set(_sem ${CMAKE_CURRENT_BINARY_DIR}/semantics)
  add_test(NAME head_displacement_semantics
           COMMAND sh -c "mkdir -p ${_sem} && ${_py} ${_ref} make-inputs --checkpoint ${_fx} --out ${_sem}/d.safetensors --displacement 0.125 -0.25 0.5 && ${_py} ${_ref} make-inputs --checkpoint ${_fx} --out ${_sem}/p1.safetensors --points --displacement 0.125 -0.25 0.5 --gripper 0.5 0.25 0.75 && ${_py} ${_ref} make-inputs --checkpoint ${_fx} --out ${_sem}/p2.safetensors --points --displacement 0.125 -0.25 0.5 --gripper -1.0 2.0 0.0625 && for f in d p1 p2; do $<TARGET_FILE:pointact-convert> run --checkpoint ${_fx} --embodiment 1 --inputs ${_sem}/$f.safetensors --out ${_sem}/$f.out.safetensors || exit 1; done && cmp ${_sem}/d.out.safetensors ${_sem}/p1.out.safetensors && cmp ${_sem}/d.out.safetensors ${_sem}/p2.out.safetensors")
  set_tests_properties(head_displacement_semantics PROPERTIES FIXTURES_REQUIRED head_fixture LABELS "models")

  # π0.5's action expert: fixtures in LeRobot's layout (F32) and openpi's (BF16), the zero-fc2 / no-spatial
  # pair of the identity test, inputs with F32 and BF16 prefix K/V; parity against reference_pi05.py.
  set(_p5 ${CMAKE_CURRENT_BINARY_DIR}/pi05_small)
  set(_p5o ${CMAKE_CURRENT_BINARY_DIR}/pi05_openpi_bf16)
  set(_p5ref ${CMAKE_CURRENT_SOURCE_DIR}/reference_pi05.py)
  set(_mkfx ${PROJECT_SOURCE_DIR}/models/tools/make_fixture.py --arch pi05 --size small)
  add_test(NAME pi05_fixture_small COMMAND ${_py} ${_mkfx} --out ${_p5} --seed 3)
  add_test(NAME pi05_fixture_openpi_bf16 COMMAND ${_py} ${_mkfx} --out ${_p5o} --seed 5 --layout openpi --dtype bf16)
  add_test(NAME pi05_fixture_zero_fc2
           COMMAND ${_py} ${_mkfx} --out ${CMAKE_CURRENT_BINARY_DIR}/pi05_zero_fc2 --seed 3 --spatial zero-fc2)
  add_test(NAME pi05_fixture_no_spatial
           COMMAND ${_py} ${_mkfx} --out ${CMAKE_CURRENT_BINARY_DIR}/pi05_no_spatial --seed 3 --spatial none)
  add_test(NAME pi05_inputs
           COMMAND sh -c "${_py} ${_p5ref} make-inputs --checkpoint ${_p5} --out ${_p5}/inputs.safetensors && ${_py} ${_p5ref} make-inputs --checkpoint ${_p5o} --out ${_p5o}/inputs.safetensors --kv-dtype bf16 --prefix-tokens 100")
  set_tests_properties(pi05_fixture_small pi05_fixture_openpi_bf16 pi05_fixture_zero_fc2 pi05_fixture_no_spatial
                       PROPERTIES FIXTURES_SETUP pi05_fixture)
  set_tests_properties(pi05_inputs PROPERTIES FIXTURES_SETUP pi05_fixture
                       DEPENDS "pi05_fixture_small;pi05_fixture_openpi_bf16")
  add_executable(pi05_head_test pi05_head_test.cpp)
  target_link_libraries(pi05_head_test PRIVATE pointact::convert pointact::models GTest::gtest GTest::gtest_main
                                               pointact_warnings)
  gtest_discover_tests(pi05_head_test DISCOVERY_MODE PRE_TEST
                       PROPERTIES ENVIRONMENT "POINTACT_FIXTURE_DIR=${CMAKE_CURRENT_BINARY_DIR}"
                                  FIXTURES_REQUIRED pi05_fixture LABELS "models")
  # fp32 ≤ 1e-4 against float64 (measured 0.6–0.8 × 10⁻⁶); int8 ≤ 2e-2 (measured 0.5 %). The converted
  # device model, with the other injection point, must match the reference of that variant.
  set(_conv $<TARGET_FILE:pointact-convert>)
  foreach(_case "pi05_parity_lerobot_fp32;${_p5};;;1e-4" "pi05_parity_openpi_bf16_fp32;${_p5o};;;1e-4"
                "pi05_parity_no_spatial;${_p5};--no-spatial;--no-spatial;1e-4"
                "pi05_parity_lerobot_int8;${_p5};--precision int8;;2e-2"
                "pi05_parity_openpi_bf16_int8;${_p5o};--precision int8;;2e-2")
    list(GET _case 0 _name)
    list(GET _case 1 _dir)
    list(GET _case 2 _run_flag)
    list(GET _case 3 _ref_flag)
    list(GET _case 4 _tol)
    add_test(NAME ${_name}
             COMMAND sh -c "${_conv} run --checkpoint ${_dir} --inputs ${_dir}/inputs.safetensors --out ${CMAKE_CURRENT_BINARY_DIR}/${_name}.safetensors ${_run_flag} && ${_py} ${_p5ref} compare --checkpoint ${_dir} --inputs ${_dir}/inputs.safetensors --actual ${CMAKE_CURRENT_BINARY_DIR}/${_name}.safetensors --tolerance ${_tol} ${_ref_flag}")
    set_tests_properties(${_name} PROPERTIES FIXTURES_REQUIRED pi05_fixture LABELS "models")
  endforeach()
  set(_p5dm ${CMAKE_CURRENT_BINARY_DIR}/pi05_device_model)
  add_test(NAME pi05_parity_device_model_time_mlp_input
           COMMAND sh -c "mkdir -p ${_p5dm} && ${_conv} convert --checkpoint ${_p5} --precision fp32 --injection time_mlp_input --out ${_p5dm}/before.safetensors && ${_conv} run --model ${_p5dm}/before.safetensors --inputs ${_p5}/inputs.safetensors --out ${_p5dm}/before.out.safetensors && ${_py} ${_p5ref} compare --checkpoint ${_p5} --inputs ${_p5}/inputs.safetensors --actual ${_p5dm}/before.out.safetensors --injection time_mlp_input")
  set_tests_properties(pi05_parity_device_model_time_mlp_input PROPERTIES FIXTURES_REQUIRED pi05_fixture
                       LABELS "models")

  # The device model runs exactly like the checkpoint it was converted from (same weights, same packing).
  set(_dm ${CMAKE_CURRENT_BINARY_DIR}/device_model)
  foreach(_prec fp32 int8)
    set(_conv $<TARGET_FILE:pointact-convert>)
    add_test(NAME head_device_model_${_prec}
             COMMAND sh -c "mkdir -p ${_dm} && \
${_conv} convert --checkpoint ${_fx} --embodiment libero_panda --precision ${_prec} --out ${_dm}/${_prec}.safetensors && \
${_conv} run --model ${_dm}/${_prec}.safetensors --inputs ${_fx}/inputs.safetensors --out ${_dm}/${_prec}.out.safetensors --precision ${_prec} --unnormalise && \
${_conv} run --checkpoint ${_fx} --embodiment 1 --inputs ${_fx}/inputs.safetensors --out ${_dm}/${_prec}.ck.safetensors --precision ${_prec} && \
${_py} ${CMAKE_CURRENT_SOURCE_DIR}/check_unnormalise.py ${_dm}/${_prec}.out.safetensors ${_fx}/statistics.json libero_panda --same-chunk-as ${_dm}/${_prec}.ck.safetensors")
    set_tests_properties(head_device_model_${_prec} PROPERTIES FIXTURES_REQUIRED head_fixture LABELS "models")
  endforeach()
endif()
