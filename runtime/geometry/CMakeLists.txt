# Camera models, SE(3), robust depth, the lift, and the calibration file.
pointact_library(geometry
  SOURCES
    src/status.cpp
    src/intrinsics.cpp
    src/camera_model.cpp
    src/rigid_transform.cpp
    src/robust_depth.cpp
    src/lift.cpp
    src/calibration_file.cpp
    src/self_check.cpp
    src/camera_fixtures.cpp
  DEPS Eigen3::Eigen pointact::core
  PRIVATE_DEPS pointact::config)
