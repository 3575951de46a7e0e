# The rig: EGL-rendered RGB-D camera, oracle VLM, backbone and arm simulators, and the demo driver.
find_library(POINTACT_EGL_LIB EGL REQUIRED)
find_library(POINTACT_GLES_LIB GLESv2 REQUIRED)
find_path(POINTACT_RIG_OPENCV_INCLUDE opencv2/imgproc.hpp PATH_SUFFIXES opencv4 REQUIRED)
foreach(_m core imgproc imgcodecs)
  find_library(POINTACT_RIG_OPENCV_${_m} NAMES opencv_${_m} REQUIRED)
  list(APPEND _rig_opencv ${POINTACT_RIG_OPENCV_${_m}})
endforeach()

pointact_library(rig
  SOURCES
    src/scene.cpp
    src/renderer.cpp
    src/oracle.cpp
    src/arm_sim.cpp
    src/backbone_sim.cpp
  DEPS pointact::geometry pointact::msgs Eigen3::Eigen
  PRIVATE_DEPS ${POINTACT_EGL_LIB} ${POINTACT_GLES_LIB} ${_rig_opencv})
target_include_directories(rig SYSTEM PRIVATE ${POINTACT_RIG_OPENCV_INCLUDE})

add_executable(pointact-rig tool/main.cpp tool/demo.cpp tool/serve.cpp tool/camera_publisher.h tool/pointactd_process.cpp
              tool/report.cpp)
target_include_directories(pointact-rig SYSTEM PRIVATE ${POINTACT_RIG_OPENCV_INCLUDE})
target_link_libraries(pointact-rig PRIVATE pointact::rig pointact::dds pointact::sensors pointact::geometry
                      pointact::config ${_rig_opencv} pointact_warnings)
set(POINTACT_RIG_OPENCV_LIBS ${_rig_opencv} PARENT_SCOPE)
set(POINTACT_RIG_OPENCV_INCLUDE ${POINTACT_RIG_OPENCV_INCLUDE} PARENT_SCOPE)
