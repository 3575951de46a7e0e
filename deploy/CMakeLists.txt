# Deployment: the systemd unit, the .deb (CPack) and pointact-flash (signed bundles, A/B install with a
# health-gated rollback). README "Flashing" is the user's guide.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "aarch64|arm64")
  set(POINTACT_DEB_ARCH arm64)
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set(POINTACT_DEB_ARCH amd64)
else()
  set(POINTACT_DEB_ARCH "${CMAKE_SYSTEM_PROCESSOR}")
endif()

# The unit twice: for the .deb (tree in /usr/lib/pointact, config in /etc/pointact) and for A/B releases
# flashed by pointact-flash (/opt/pointact/current, the release's own config).
function(pointact_render_unit out flavour bin config prestart)
  set(POINTACT_UNIT_FLAVOUR "${flavour}")
  set(POINTACT_UNIT_PRESTART "${prestart}")
  set(POINTACT_UNIT_BIN "${bin}")
  set(POINTACT_UNIT_CONFIG "${config}")
  configure_file(${CMAKE_CURRENT_SOURCE_DIR}/systemd/pointactd.service.in ${out} @ONLY)
endfunction()
# A/B: before each start, as root ("+"), undo a switch whose health gate never finished (reboot or power
# loss mid-push; deploy/flash/target.sh recover). Only when /opt/pointact, its state/ and target.sh are
# root's and writable by nobody else: root never runs a script another user could have changed.
# "-": a robot without state/target.sh still starts. ($$ is a literal $ in a unit file.)
set(POINTACT_AB_PRESTART "# A switch whose health gate never finished (reboot, power loss) is undone first, if\n\
# /opt/pointact, its state/ and state/target.sh belong to root and no one else may write them.\n\
ExecStartPre=-+/bin/sh -c 'for p in /opt/pointact /opt/pointact/state /opt/pointact/state/target.sh; do \
[ -n \"$$(find \"$$p\" -maxdepth 0 -user 0 ! -perm /022 2>/dev/null)\" ] || exit 0; done; \
exec /bin/bash /opt/pointact/state/target.sh recover'\n")
set(POINTACT_AB_PRESTART "${POINTACT_AB_PRESTART}" PARENT_SCOPE)
pointact_render_unit(${CMAKE_CURRENT_BINARY_DIR}/deb/pointactd.service "Debian package"
                     /usr/lib/pointact/bin /etc/pointact/pointactd.yaml "")
pointact_render_unit(${CMAKE_CURRENT_BINARY_DIR}/ab/pointactd.service "A/B releases of pointact-flash"
                     /opt/pointact/current/bin /opt/pointact/current/config/pointactd.yaml "${POINTACT_AB_PRESTART}")
set(POINTACT_UNIT_TEMPLATE ${CMAKE_CURRENT_SOURCE_DIR}/systemd/pointactd.service.in PARENT_SCOPE)

# What the tree is, for pointact-flash's manifest (a cross tree cannot be asked by running it).
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/BUILD_INFO
     "version ${PROJECT_VERSION}\ngit ${POINTACT_GIT_REVISION}\narch ${POINTACT_DEB_ARCH}\nmultiarch ${POINTACT_MULTIARCH}\n")

install(FILES ${CMAKE_CURRENT_BINARY_DIR}/BUILD_INFO DESTINATION share/pointact COMPONENT firmware)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/ab/pointactd.service DESTINATION share/pointact/systemd COMPONENT firmware)
# pointact-flash in the tree too: status and rollback can then be run on the robot itself.
install(PROGRAMS flash/pointact-flash DESTINATION bin COMPONENT firmware)
install(PROGRAMS flash/target.sh DESTINATION share/pointact/flash COMPONENT firmware)
install(PROGRAMS security/pointact-security DESTINATION bin COMPONENT firmware)

# The .deb: the firmware tree under /usr/lib/pointact plus these absolute paths (component deb,
# EXCLUDE_FROM_ALL: a plain `cmake --install` never writes into this machine's /etc or /lib).
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/deb/pointactd.service DESTINATION /lib/systemd/system COMPONENT deb EXCLUDE_FROM_ALL)
install(FILES ${PROJECT_SOURCE_DIR}/firmware/pointactd/pointactd.yaml DESTINATION /etc/pointact COMPONENT deb EXCLUDE_FROM_ALL)
install(FILES deb/copyright DESTINATION /usr/share/doc/pointact COMPONENT deb EXCLUDE_FROM_ALL)
set(_changelog ${CMAKE_CURRENT_BINARY_DIR}/deb/changelog.gz)  # a native package: changelog.gz
add_custom_command(OUTPUT ${_changelog}
                   COMMAND gzip -9n -c ${CMAKE_CURRENT_SOURCE_DIR}/deb/changelog > ${_changelog}
                   DEPENDS deb/changelog VERBATIM)
add_custom_target(pointact_deb_changelog ALL DEPENDS ${_changelog})
install(FILES ${_changelog} DESTINATION /usr/share/doc/pointact COMPONENT deb EXCLUDE_FROM_ALL)
configure_file(deb/lintian-overrides.in ${CMAKE_CURRENT_BINARY_DIR}/deb/lintian-overrides @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/deb/lintian-overrides DESTINATION /usr/share/lintian/overrides RENAME pointact
        COMPONENT deb EXCLUDE_FROM_ALL)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME pointact)
set(CPACK_PACKAGE_VERSION "${PROJECT_VERSION}")
set(CPACK_PACKAGE_CONTACT "pointact maintainers <maintainers@pointact.invalid>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "grounded-point VLA action-head runtime for robot arms")
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION
    "pointactd runs a fine-tuned vision-language-action model's action head on\n\
the robot computer and makes it follow a grounded 3D point from a remote VLM.\n\
The package holds the self-contained firmware tree (pointactd, pointact-arm,\n\
pointact-flash, a bundled Cyclone DDS), its configuration in /etc/pointact\n\
and a systemd service with a progress watchdog.")
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE ${POINTACT_DEB_ARCH})
# The tree carries its libraries but glibc (README "Flashing"); adduser for the system user.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "libc6 (>= 2.36), adduser")
set(CPACK_DEBIAN_PACKAGE_HOMEPAGE "https://github.com/pointact/pointact")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr/lib/pointact)
set(CPACK_INSTALL_PREFIX /usr/lib/pointact)
set(CPACK_SET_DESTDIR ON)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
set(CPACK_STRIP_FILES ON)  # Debian policy; debug builds of the firmware come from the build folder
set(CPACK_INSTALL_CMAKE_PROJECTS "${CMAKE_BINARY_DIR};pointact;firmware;/;${CMAKE_BINARY_DIR};pointact;deb;/")
set(CPACK_OUTPUT_FILE_PREFIX ${CMAKE_BINARY_DIR}/packages)
foreach(_s postinst prerm postrm conffiles)
  configure_file(deb/${_s} ${CMAKE_CURRENT_BINARY_DIR}/deb/control/${_s} COPYONLY)
endforeach()
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    "${CMAKE_CURRENT_BINARY_DIR}/deb/control/postinst;${CMAKE_CURRENT_BINARY_DIR}/deb/control/prerm;\
${CMAKE_CURRENT_BINARY_DIR}/deb/control/postrm;${CMAKE_CURRENT_BINARY_DIR}/deb/control/conffiles")
include(CPack)
