# bench/tool: pointact-bench (head, pipeline, memory). Built with the normal tree, for the host and the
# robot computers alike: it needs nothing beyond pointact's own libraries.
add_executable(pointact-bench
  src/main.cpp
  src/head_bench.cpp
  src/head_inputs.cpp
  src/machine_report.cpp
  src/memory_bench.cpp
  src/pipeline_bench.cpp
  src/report_io.cpp)
target_link_libraries(pointact-bench PRIVATE pointact::bench_machine pointact::models pointact::pipeline
                      pointact::geometry pointact::core pointact_warnings)
install(TARGETS pointact-bench RUNTIME DESTINATION bin COMPONENT bench)
if(POINTACT_STATIC_FIRMWARE)
  # Runs on the robot computer next to pointactd: the same linking (libstdc++ in, lib/ beside bin/).
  target_link_options(pointact-bench PRIVATE -static-libstdc++ -static-libgcc -Wl,--as-needed -Wl,--disable-new-dtags)
  set_target_properties(pointact-bench PROPERTIES INSTALL_RPATH "$ORIGIN/../lib")
endif()
