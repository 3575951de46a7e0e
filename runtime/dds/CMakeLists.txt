# Cyclone DDS adapters: the one participant, pointact's QoS table, readers that take into preallocated
# samples, and the shipped XML profiles (loopback for tests and the rig, large-sample tuning).
pointact_library(dds
  SOURCES
    src/participant.cpp
    src/loopback_confine.cpp
    src/dds_config.cpp
    src/qos.cpp
    src/endpoint.cpp
    src/waitset.cpp
  DEPS pointact::msgs pointact::core pointact::config CycloneDDS::ddsc)
install(FILES profiles/loopback.xml profiles/robot.xml profiles/secure.xml DESTINATION share/pointact/dds COMPONENT firmware)

# The shipped profiles are compiled into the library, so pointactd needs no data files to use them.
set(_profiles_cpp "${CMAKE_CURRENT_BINARY_DIR}/builtin_profiles.cpp")
set(_text "// Generated from runtime/dds/profiles/*.xml by runtime/dds/CMakeLists.txt.\n#include <cstring>\nnamespace pointact::dds {\nconst char* builtin_profile_xml_impl(const char* name) {\n")
foreach(_p loopback robot secure)
  file(READ "${CMAKE_CURRENT_SOURCE_DIR}/profiles/${_p}.xml" _xml)
  string(APPEND _text "  if (std::strcmp(name, \"${_p}\") == 0) return R\"pointact_xml(${_xml})pointact_xml\";\n")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/profiles/${_p}.xml")
endforeach()
string(APPEND _text "  return nullptr;\n}\n}  // namespace pointact::dds\n")
file(CONFIGURE OUTPUT "${_profiles_cpp}" CONTENT "${_text}" @ONLY)
target_sources(dds PRIVATE "${_profiles_cpp}")
