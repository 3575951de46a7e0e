# calibration/: pointact-calib (camera intrinsics, hand-eye, depth checks, lift, synthetic data) and the
# library behind it. It writes the calibration file pointactd reads (runtime/geometry owns the format).
# Host only for now: it needs OpenCV 4.6 (calib3d, contrib aruco), which the arm64 sysroot lacks.
if(CMAKE_CROSSCOMPILING)
  set(_calib_default OFF)
else()
  set(_calib_default ON)
endif()
option(POINTACT_BUILD_CALIB "Build pointact-calib (needs OpenCV calib3d, imgcodecs and contrib aruco)" ${_calib_default})
if(NOT POINTACT_BUILD_CALIB)
  return()
endif()

pointact_opencv(core imgproc imgcodecs calib3d aruco)
set(_calib_opencv pointact::opencv_core pointact::opencv_imgproc pointact::opencv_imgcodecs pointact::opencv_calib3d
                  pointact::opencv_aruco)

pointact_library(calibration
  SOURCES
    src/board.cpp
    src/board_render.cpp
    src/intrinsics_calib.cpp
    src/handeye.cpp
    src/depth_check.cpp
    src/synthetic.cpp
  DEPS pointact::geometry Eigen3::Eigen ${_calib_opencv}
  PRIVATE_DEPS pointact::yaml_cpp)

add_executable(pointact-calib
  tool/main.cpp tool/cli_common.cpp tool/cmd_intrinsics.cpp tool/cmd_handeye.cpp tool/cmd_depthcheck.cpp
  tool/cmd_lift.cpp tool/cmd_camera_info.cpp tool/cmd_synth.cpp tool/capture.cpp tool/report.cpp)
target_link_libraries(pointact-calib PRIVATE pointact::calibration pointact::geometry pointact::sensors pointact::dds pointact::dds_camera
                      pointact::msgs pointact::core pointact_warnings)
install(TARGETS pointact-calib RUNTIME DESTINATION bin COMPONENT tools)
# Optimised also in Debug test builds: rendering synthetic boards casts millions of rays per image.
target_compile_options(calibration PRIVATE -O2)
