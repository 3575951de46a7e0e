# pointactd: the on-robot binary. Links no OpenCV and no EGL (DESIGN.md §2).
# The service side of pointactd (systemd notify + progress watchdog, the update health gate), a library
# so that tests/firmware exercises it directly.
add_library(pointactd_service STATIC pointactd/sd_notify.cpp pointactd/health_gate.cpp)
target_include_directories(pointactd_service PUBLIC pointactd)
target_link_libraries(pointactd_service PUBLIC pointact::node pointact::dds pointact::pipeline PRIVATE pointact_warnings)

add_executable(pointactd
  pointactd/main.cpp
  pointactd/dds_probe.cpp)
target_link_libraries(pointactd PRIVATE pointactd_service pointact::node pointact::geometry CycloneDDS::ddsc
                      pointact_warnings)
target_compile_definitions(pointactd PRIVATE
  POINTACT_VERSION="${PROJECT_VERSION}" POINTACT_GIT_REVISION="${POINTACT_GIT_REVISION}")

if(CMAKE_LIBRARY_ARCHITECTURE)
  set(POINTACT_MULTIARCH "${CMAKE_LIBRARY_ARCHITECTURE}")
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set(POINTACT_MULTIARCH "x86_64-linux-gnu")
else()
  set(POINTACT_MULTIARCH "${CMAKE_SYSTEM_PROCESSOR}-linux-gnu")
endif()
set(POINTACT_MULTIARCH "${POINTACT_MULTIARCH}" PARENT_SCOPE)
# Where Debian's libddsc looks for the DDS Security plugins when the install tree has none.
target_compile_definitions(pointactd PRIVATE POINTACT_MULTIARCH_DIR="/usr/lib/${POINTACT_MULTIARCH}")

if(POINTACT_STATIC_FIRMWARE)
  # Everything Debian ships as a static archive is linked in (libstdc++, libgcc, yaml-cpp, our own
  # libraries); glibc and Cyclone DDS stay shared. DT_RPATH (not RUNPATH) so that the bundled lib/
  # is also searched for libddsc's own dependencies.
  target_link_options(pointactd PRIVATE -static-libstdc++ -static-libgcc -Wl,--as-needed -Wl,--disable-new-dtags)
  set_target_properties(pointactd PROPERTIES INSTALL_RPATH "$ORIGIN/../lib")
endif()

install(TARGETS pointactd RUNTIME DESTINATION bin COMPONENT firmware)
install(FILES pointactd/pointactd.yaml DESTINATION share/pointact COMPONENT firmware)
if(POINTACT_STATIC_FIRMWARE)
  if(CMAKE_CROSSCOMPILING)
    set(_search ${POINTACT_CROSS_LIBDIRS})
  else()
    set(_search /usr/lib/${POINTACT_MULTIARCH} /lib/${POINTACT_MULTIARCH} /usr/lib /lib)
  endif()
  install(CODE "
    execute_process(COMMAND \"${CMAKE_COMMAND}\"
      \"-DEXE=\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/bin/pointactd\"
      \"-DDEST=\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/lib\"
      -DREADELF=${CMAKE_READELF} \"-DSEARCH_DIRS=${_search}\" -DMULTIARCH=${POINTACT_MULTIARCH}
      \"-DPLUGINS=libdds_security_auth.so;libdds_security_ac.so;libdds_security_crypto.so\"
      -P \"${PROJECT_SOURCE_DIR}/cmake/BundleRuntimeLibs.cmake\" RESULT_VARIABLE _rc)
    if(NOT _rc EQUAL 0)
      message(FATAL_ERROR \"bundling pointactd's shared libraries failed\")
    endif()" COMPONENT firmware)
endif()

# pointact-arm: the arm-side executor process (runtime/arm), next to or on the arm's computer.
add_executable(pointact-arm pointact-arm/main.cpp)
target_link_libraries(pointact-arm PRIVATE pointact::arm pointact::dds CycloneDDS::ddsc pointact_warnings)
target_compile_definitions(pointact-arm PRIVATE
  POINTACT_VERSION="${PROJECT_VERSION}" POINTACT_GIT_REVISION="${POINTACT_GIT_REVISION}")
if(POINTACT_STATIC_FIRMWARE)
  target_link_options(pointact-arm PRIVATE -static-libstdc++ -static-libgcc -Wl,--as-needed -Wl,--disable-new-dtags)
  set_target_properties(pointact-arm PROPERTIES INSTALL_RPATH "$ORIGIN/../lib")
endif()
install(TARGETS pointact-arm RUNTIME DESTINATION bin COMPONENT firmware)
install(FILES pointact-arm/pointact-arm.yaml DESTINATION share/pointact COMPONENT firmware)
