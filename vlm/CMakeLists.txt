# vlm/: pointact-vlm, the bridge from pointactd's DDS images and instructions to a VLM behind an
# OpenAI-compatible chat-completions endpoint (vLLM, SGLang, llama.cpp's server). A host program: it runs
# next to the VLM server, not on the robot computer (vlm/README.md). HTTP through libcurl, JSON through
# nlohmann-json; the point formats and their parser are runtime/vlm_formats (shared with pointactd).
if(CMAKE_CROSSCOMPILING)
  set(_vlm_default OFF)
else()
  set(_vlm_default ON)
endif()
option(POINTACT_BUILD_VLM "Build pointact-vlm (needs libcurl and nlohmann-json)" ${_vlm_default})
if(NOT POINTACT_BUILD_VLM)
  return()
endif()
find_package(CURL REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)

pointact_library(vlm_bridge
  SOURCES
    src/base64.cpp
    src/http_client.cpp
    src/retry_policy.cpp
    src/chat_request.cpp
    src/bridge_config.cpp
    src/bridge.cpp
  DEPS pointact::vlm_formats pointact::dds pointact::msgs pointact::core
  PRIVATE_DEPS CURL::libcurl nlohmann_json::nlohmann_json pointact::config)

add_executable(pointact-vlm tool/main.cpp)
target_link_libraries(pointact-vlm PRIVATE pointact::vlm_bridge pointact::dds pointact_warnings)
target_compile_definitions(pointact-vlm PRIVATE
  POINTACT_VERSION="${PROJECT_VERSION}" POINTACT_GIT_REVISION="${POINTACT_GIT_REVISION}")
install(TARGETS pointact-vlm RUNTIME DESTINATION bin COMPONENT host)
install(FILES pointact-vlm.yaml DESTINATION share/pointact COMPONENT host)
