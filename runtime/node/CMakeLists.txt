# pointactd's process: the config file, and the node that wires DDS, the sensor source, the pipeline
# and its threads (control, ingest, publisher, VLM images). The DDS boundary (msg_convert) is here:
# the pipeline below sees plain structs only.
pointact_library(node
  SOURCES
    src/node_config.cpp
    src/log_line.cpp
    src/msg_convert.cpp
    src/transition_log.cpp
    src/rate_pacer.cpp
    src/node.cpp
  DEPS pointact::pipeline pointact::dds pointact::dds_camera pointact::sensors pointact::core pointact::kernels
  PRIVATE_DEPS pointact::config)
