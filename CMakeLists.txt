cmake_minimum_required(VERSION 3.25)
project(pointact VERSION 0.1.0 DESCRIPTION "Grounded-point VLA action-head runtime for robot arms"
        LANGUAGES C CXX)  # C: Cyclone's idlc emits C

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_C_STANDARD 11)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(POINTACT_BUILD_TESTS "Build the test suite (GoogleTest)" ON)
option(POINTACT_STATIC_FIRMWARE
       "Link pointactd statically except glibc and Cyclone DDS (Debian ships no static DDS)" ON)
option(POINTACT_SANITIZE "Build everything with ASan + UBSan" OFF)
option(POINTACT_FUZZ "libFuzzer targets (fuzz/; clang, ASan + UBSan; preset fuzz)" OFF)
if(CMAKE_CROSSCOMPILING)
  set(_opencv_default OFF)  # no arm64 OpenCV in the sysroot; the OpenCV cross-check runs on the host
else()
  set(_opencv_default ON)
endif()
option(POINTACT_OPENCV_TESTS "Tests that compare against OpenCV (needs libopencv-calib3d-dev)" ${_opencv_default})

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(PointactCompile)
include(PointactDeps)

add_subdirectory(kernels)
add_subdirectory(runtime)
add_subdirectory(models)
add_subdirectory(firmware)
add_subdirectory(calibration)
add_subdirectory(vlm)
add_subdirectory(bench)
add_subdirectory(deploy)
add_subdirectory(fuzz)
if(POINTACT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
