# pointactd's process: the config file, and the node that wires DDS, the sensor source, the pipeline
# and its threads (control, ingest, publisher, VLM images).
pointact_library(node
  SOURCES
    src/node_config.cpp
    src/node.cpp
  DEPS pointact::pipeline pointact::dds pointact::sensors pointact::core pointact::kernels
  PRIVATE_DEPS pointact::config)
