# models/: the weight container (safetensors) first; the device model format, the GR00T N1.6 head graph
# with the spatial MLP, memory planning and pointact-convert build on it (models issue).
pointact_library(models
  SOURCES src/safetensors.cpp src/gr00t_head.cpp src/sha256.cpp
  DEPS pointact::kernels pointact::core
  PRIVATE_DEPS pointact::yaml_cpp)

add_executable(pointact-convert tools/pointact_convert.cpp)
target_link_libraries(pointact-convert PRIVATE pointact::models pointact::yaml_cpp pointact_warnings)
install(TARGETS pointact-convert RUNTIME DESTINATION bin COMPONENT tools)
