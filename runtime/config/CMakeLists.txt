# Strict YAML reading shared by the calibration file and the pointactd config.
pointact_library(config
  SOURCES src/yaml_reader.cpp
  DEPS pointact::yaml_cpp pointact::core)
