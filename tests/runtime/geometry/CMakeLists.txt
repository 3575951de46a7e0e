pointact_test(geometry_test
  SOURCES camera_model_test.cpp robust_depth_test.cpp lift_test.cpp calibration_file_test.cpp
          rigid_transform_test.cpp self_check_test.cpp
  DEPS pointact::geometry)
target_compile_definitions(geometry_test PRIVATE POINTACT_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")

if(POINTACT_OPENCV_TESTS)
  pointact_test(geometry_opencv_test SOURCES opencv_projection_test.cpp DEPS pointact::geometry pointact::opencv_calib3d pointact::opencv_core)
endif()
