# The Status error type, the JSON reader and writer, files, time, lock-free hand-off between threads,
# latency statistics, real-time thread settings.
pointact_library(core
  SOURCES
    src/status.cpp
    src/cli.cpp
    src/service_cli.cpp
    src/json_writer.cpp
    src/json_read.cpp
    src/file_io.cpp
    src/durable_file.cpp
    src/clock.cpp
    src/latency_stats.cpp
    src/realtime.cpp
  DEPS Threads::Threads nlohmann_json::nlohmann_json)
