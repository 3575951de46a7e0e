# The arm side of the action chunk (runtime/arm/README.md): the executor that turns chunks into a
# setpoint stream (latency compensation, blending, SE(3) interpolation, limits, watchdog), its DDS loop
# and its config. pointact-arm (firmware/pointact-arm) and the rig's simulated arm run it.
pointact_library(arm
  SOURCES
    src/executor_config.cpp
    src/executor.cpp
    src/arm_loop.cpp
    src/arm_config.cpp
  DEPS pointact::safety pointact::msgs pointact::dds pointact::core
  PRIVATE_DEPS pointact::config)
