# Cross-compiles for aarch64 (Jetson Orin/Thor, Raspberry Pi 5 class) with Debian's
# g++-aarch64-linux-gnu against the arm64 builds of our Debian dependencies, unpacked by
# `scripts/deps.sh --aarch64` into .deps/sysroot-aarch64. Tests run under qemu-aarch64-static.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)

get_filename_component(_pointact_root "${CMAKE_CURRENT_LIST_DIR}/../.." ABSOLUTE)
set(POINTACT_AARCH64_SYSROOT "${_pointact_root}/.deps/sysroot-aarch64" CACHE PATH
    "arm64 Debian packages unpacked by scripts/deps.sh --aarch64")
if(NOT EXISTS "${POINTACT_AARCH64_SYSROOT}/.pointact-sysroot")
  message(FATAL_ERROR "No arm64 sysroot at ${POINTACT_AARCH64_SYSROOT}: run scripts/deps.sh --aarch64 first")
endif()
set(POINTACT_CROSS_LIBDIRS
    "${POINTACT_AARCH64_SYSROOT}/usr/lib/aarch64-linux-gnu"
    "${POINTACT_AARCH64_SYSROOT}/lib/aarch64-linux-gnu"
    "/usr/aarch64-linux-gnu/lib")

set(CMAKE_FIND_ROOT_PATH "${POINTACT_AARCH64_SYSROOT}" /usr/aarch64-linux-gnu)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)  # idlc and friends are host tools
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# Debian keeps arch-specific headers (dds/features.h, openssl/opensslconf.h) in the multiarch dir,
# which the cross compiler only searches under its own prefix.
set(CMAKE_C_FLAGS_INIT "-isystem ${POINTACT_AARCH64_SYSROOT}/usr/include/aarch64-linux-gnu")
set(CMAKE_CXX_FLAGS_INIT "-isystem ${POINTACT_AARCH64_SYSROOT}/usr/include/aarch64-linux-gnu")
# The linker must find libddsc's own dependencies (iceoryx, ssl) to check them.
string(JOIN ":" _rpath_link ${POINTACT_CROSS_LIBDIRS})
set(CMAKE_EXE_LINKER_FLAGS_INIT "-Wl,-rpath-link,${_rpath_link}")
set(CMAKE_SHARED_LINKER_FLAGS_INIT "-Wl,-rpath-link,${_rpath_link}")

# ctest runs every test binary through qemu (the sysroot's libddsc0debian/ too: Cyclone's DDS Security
# plugins, which libddsc dlopens by name); QEMU_CPU (cortex-a72, cortex-a76, max,sve=off) may be set
# per test to pick the emulated core.
set(CMAKE_CROSSCOMPILING_EMULATOR
    /usr/bin/qemu-aarch64-static -L /usr/aarch64-linux-gnu
    -E "LD_LIBRARY_PATH=${POINTACT_AARCH64_SYSROOT}/usr/lib/aarch64-linux-gnu:${POINTACT_AARCH64_SYSROOT}/lib/aarch64-linux-gnu:${POINTACT_AARCH64_SYSROOT}/usr/lib/aarch64-linux-gnu/libddsc0debian")
