# bench/: throughput benchmarks and the rig of simulated peers (camera, VLM, backbone, arm).
# Off by default: benchmarks need peers (oneDNN) that tests never need. bench/kernels.sh turns it on.
option(POINTACT_BUILD_BENCH "Build the benchmarks (needs libbenchmark-dev, libdnnl-dev)" OFF)
add_subdirectory(machine)
add_subdirectory(tool)
if(POINTACT_BUILD_BENCH)
  add_subdirectory(kernels)
endif()

# The rig is part of the normal host build: the demo and the integration tests drive pointactd with it.
# Host only (EGL/GLES and OpenCV come from the host's Mesa and Debian packages).
if(CMAKE_CROSSCOMPILING)
  set(_rig_default OFF)
else()
  set(_rig_default ON)
endif()
option(POINTACT_BUILD_RIG "Build the simulated rig (needs EGL, GLES 3, OpenCV imgproc/imgcodecs)" ${_rig_default})
if(POINTACT_BUILD_RIG)
  add_subdirectory(rig)
  add_subdirectory(chart)  # uses the rig's OpenCV libraries
endif()
