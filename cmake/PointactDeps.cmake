# Third-party dependencies, all from Debian packages (scripts/deps.sh installs them; for aarch64 they
# come from the arm64 sysroot the cross toolchain file points CMake at).

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
# nlohmann-json (header only): the one JSON reader (core/json_read.h) and the VLM bridge's requests.
find_package(nlohmann_json 3.10 REQUIRED)

# Image files and the VLM's JPEG stream: libpng (16-bit depth PNG of replay folders; OpenCV is not
# allowed in the firmware) with zlib, and libjpeg-turbo's libjpeg API. All three linked statically.
function(pointact_static_import name header lib)
  find_path(POINTACT_${name}_INCLUDE_DIR ${header} REQUIRED)
  find_library(POINTACT_${name}_STATIC NAMES ${lib} REQUIRED)
  add_library(pointact_${name} STATIC IMPORTED GLOBAL)
  set_target_properties(pointact_${name} PROPERTIES IMPORTED_LOCATION "${POINTACT_${name}_STATIC}"
                        INTERFACE_INCLUDE_DIRECTORIES "${POINTACT_${name}_INCLUDE_DIR}")
  add_library(pointact::${name} ALIAS pointact_${name})
endfunction()
pointact_static_import(zlib zlib.h libz.a)
pointact_static_import(png png.h libpng16.a)
set_property(TARGET pointact_png PROPERTY INTERFACE_LINK_LIBRARIES pointact::zlib m)
pointact_static_import(jpeg jpeglib.h libjpeg.a)

# yaml-cpp: the one parser for calibration and config. Debian ships libyaml-cpp.a; we link it
# statically so the firmware carries no libyaml-cpp.so dependency.
find_path(POINTACT_YAMLCPP_INCLUDE_DIR yaml-cpp/yaml.h REQUIRED)
find_library(POINTACT_YAMLCPP_STATIC NAMES libyaml-cpp.a REQUIRED)
add_library(pointact_yaml_cpp STATIC IMPORTED GLOBAL)
set_target_properties(pointact_yaml_cpp PROPERTIES
  IMPORTED_LOCATION "${POINTACT_YAMLCPP_STATIC}"
  INTERFACE_INCLUDE_DIRECTORIES "${POINTACT_YAMLCPP_INCLUDE_DIR}")
add_library(pointact::yaml_cpp ALIAS pointact_yaml_cpp)

# Cyclone DDS 0.10 (C API). Shared only: Debian has no libddsc.a (shared/docs/dds.md §1).
find_package(CycloneDDS 0.10 REQUIRED CONFIG)

if(POINTACT_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()

# OpenCV, the one way: pointact_opencv(core calib3d …) defines pointact::opencv_<module> imported targets
# (once each). Debian's per-module -dev packages ship no OpenCVConfig.cmake (only libopencv-dev, which
# pulls in every module), so each module is found directly. Calibration, the rig and tests use it; the
# firmware never does (DESIGN.md §2).
function(pointact_opencv)
  find_path(POINTACT_OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
  foreach(_m IN LISTS ARGN)
    if(TARGET pointact::opencv_${_m})
      continue()
    endif()
    find_library(POINTACT_OPENCV_${_m} NAMES opencv_${_m} REQUIRED)
    add_library(pointact_opencv_${_m} SHARED IMPORTED GLOBAL)
    set_target_properties(pointact_opencv_${_m} PROPERTIES IMPORTED_LOCATION "${POINTACT_OPENCV_${_m}}"
                          INTERFACE_INCLUDE_DIRECTORIES "${POINTACT_OPENCV_INCLUDE_DIR}")
    add_library(pointact::opencv_${_m} ALIAS pointact_opencv_${_m})
  endforeach()
endfunction()
if(POINTACT_BUILD_TESTS AND POINTACT_OPENCV_TESTS)
  pointact_opencv(core calib3d)
endif()
