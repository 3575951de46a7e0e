# Camera frames into pointactd: a stamped depth history (the grounding is lifted with the frame of its
# source image), the newest color frame for the VLM, and the sources behind one interface: a recorded
# replay folder (the DDS camera source is runtime/dds_camera: this module links no DDS).
pointact_library(sensors
  SOURCES
    src/depth_history.cpp
    src/png_io.cpp
    src/jpeg_encoder.cpp
    src/replay_folder.cpp
    src/replay_source.cpp
  DEPS pointact::core pointact::geometry
  PRIVATE_DEPS pointact::png pointact::jpeg)
