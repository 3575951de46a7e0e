pointact_test(pipeline_test SOURCES vlm_reply_test.cpp subgoal_test.cpp node_config_test.cpp vl_features_test.cpp
              DEPS pointact::pipeline pointact::node)
target_compile_definitions(pipeline_test PRIVATE POINTACT_EXAMPLE_CONFIG="${PROJECT_SOURCE_DIR}/firmware/pointactd/pointactd.yaml")
