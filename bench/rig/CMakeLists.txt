# The rig: EGL-rendered RGB-D camera, oracle VLM, backbone and arm simulators, and the demo driver.
find_library(POINTACT_EGL_LIB EGL REQUIRED)
find_library(POINTACT_GLES_LIB GLESv2 REQUIRED)
pointact_opencv(core imgproc imgcodecs)
set(_rig_opencv pointact::opencv_core pointact::opencv_imgproc pointact::opencv_imgcodecs)

pointact_library(rig
  SOURCES
    src/scene.cpp
    src/renderer.cpp
    src/oracle.cpp
    src/arm_sim.cpp
    src/backbone_sim.cpp
    src/blend_replay.cpp
    src/episode_setup.cpp
    src/expert.cpp
  DEPS pointact::geometry pointact::msgs pointact::arm pointact::vlm_formats pointact::kernels pointact::pipeline Eigen3::Eigen
  PRIVATE_DEPS ${POINTACT_EGL_LIB} ${POINTACT_GLES_LIB} ${_rig_opencv})

# The stand-in VLM server (OpenAI-compatible, loopback): the demo and the bridge's tests talk to it.
if(NOT TARGET pointact::vlm_bridge)
  message(FATAL_ERROR "the rig's demo runs the VLM bridge: POINTACT_BUILD_RIG needs POINTACT_BUILD_VLM")
endif()
find_package(nlohmann_json 3.10 REQUIRED)
pointact_library(rig_vlm_server
  SOURCES src/vlm_server.cpp
  DEPS pointact::core
  PRIVATE_DEPS pointact::vlm_bridge nlohmann_json::nlohmann_json pointact::opencv_core pointact::opencv_imgproc
               pointact::opencv_imgcodecs)

add_executable(pointact-rig tool/main.cpp tool/demo.cpp tool/rig_session.cpp tool/soak.cpp tool/serve.cpp tool/camera_publisher.h tool/pointactd_process.cpp
              tool/report.cpp tool/vlm_server_main.cpp tool/prefix_transfer.cpp tool/collect.cpp tool/eval.cpp)
target_link_libraries(pointact-rig PRIVATE pointact::rig pointact::rig_vlm_server pointact::dds pointact::sensors pointact::geometry pointact::pipeline
                      pointact::config pointact::models ${_rig_opencv} pointact_warnings)
