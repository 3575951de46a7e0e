# bench/chart: pointact-bench-chart, the PNG of bench/compare.sh (OpenCV drawing; host only, with the rig's
# OpenCV libraries).
add_executable(pointact-bench-chart chart_main.cpp)
target_include_directories(pointact-bench-chart SYSTEM PRIVATE ${POINTACT_RIG_OPENCV_INCLUDE})
target_link_libraries(pointact-bench-chart PRIVATE pointact::yaml_cpp ${POINTACT_RIG_OPENCV_LIBS} pointact_warnings)
