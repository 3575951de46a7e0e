# The offline converter's library (GR00T N1.6 checkpoint → pointact device model): embodiment and
# statistics, SHA-256 of the source, progress, per-linear error report. Used by pointact-convert only;
# pointactd does not link it (tests/firmware checks its binary holds none of these symbols).
pointact_library(convert
  SOURCES
    src/convert_checkpoint.cpp
    src/sha256.cpp
  DEPS pointact::models pointact::core)
