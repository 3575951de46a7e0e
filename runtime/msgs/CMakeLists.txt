# pointact's DDS types: IDL compiled by Cyclone's idlc at build time, one static library that compiles
# the generated C once (idlc_generate's INTERFACE library would compile it in every consumer).
idlc_generate(TARGET pointact_msgs_idl FILES idl/pointact_msgs.idl idl/ros_interfaces.idl
              WARNINGS no-implicit-extensibility DEFAULT_EXTENSIBILITY final)
add_library(msgs STATIC src/topics.cpp)
add_library(pointact::msgs ALIAS msgs)
target_include_directories(msgs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${CMAKE_CURRENT_BINARY_DIR})
# PRIVATE: the generated .c are INTERFACE sources of pointact_msgs_idl and must compile here only.
target_link_libraries(msgs PUBLIC CycloneDDS::ddsc PRIVATE pointact_msgs_idl pointact_warnings)
