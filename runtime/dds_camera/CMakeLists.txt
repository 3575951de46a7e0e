# The DDS camera source (realsense-ros topics) behind the sensors interface. Its own module so that
# runtime/sensors, and the pipeline above it, stay free of DDS.
pointact_library(dds_camera
  SOURCES src/dds_camera_source.cpp
  DEPS pointact::sensors pointact::dds pointact::msgs pointact::geometry)
