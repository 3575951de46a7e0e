# models/: the weight container (safetensors) first; the device model format, the GR00T N1.6 head graph
# and the π0.5 action expert, both with the spatial MLP, memory planning and pointact-convert build on it.
pointact_library(models
  SOURCES
    src/safetensors.cpp
    src/device_model.cpp
    src/linear.cpp
    src/head_config.cpp
    src/gr00t_head_load.cpp
    src/gr00t_head.cpp
    src/pi05_head_load.cpp
    src/pi05_head.cpp
  DEPS pointact::kernels pointact::core)

add_subdirectory(convert)

add_executable(pointact-convert tools/pointact_convert.cpp tools/pi05_commands.cpp tools/run_inputs.cpp)
target_link_libraries(pointact-convert PRIVATE pointact::convert pointact::models pointact_warnings)
install(TARGETS pointact-convert RUNTIME DESTINATION bin COMPONENT tools)
