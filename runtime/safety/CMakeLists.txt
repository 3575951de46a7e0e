# The output envelope (workspace box, step and speed limits, gripper range, finiteness) that pointactd
# checks before publishing a chunk and the arm-side executor checks again before executing it. DDS-free.
pointact_library(safety
  SOURCES
    src/rotation.cpp
    src/envelope.cpp
    src/envelope_config.cpp
  DEPS Eigen3::Eigen pointact::core pointact::config)
