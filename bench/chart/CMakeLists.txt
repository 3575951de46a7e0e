# bench/chart: pointact-bench-chart, the PNG of bench/compare.sh (OpenCV drawing; host only).
pointact_opencv(core imgproc imgcodecs)
add_executable(pointact-bench-chart chart_main.cpp)
target_link_libraries(pointact-bench-chart PRIVATE pointact::yaml_cpp pointact::opencv_core pointact::opencv_imgproc
                      pointact::opencv_imgcodecs pointact_warnings)
