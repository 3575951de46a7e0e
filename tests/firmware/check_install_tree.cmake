# Installs the firmware component into PREFIX and checks the tree is self-contained: lib/ holds
cmake_policy(VERSION 3.25)
# exactly Cyclone DDS's runtime closure (minus glibc), and bin/pointactd and bin/pointact-arm run from it without
# LD_LIBRARY_PATH (under qemu for aarch64, whose loader never sees the build sysroot).
file(REMOVE_RECURSE "${PREFIX}")
execute_process(COMMAND ${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${PREFIX}" --component firmware
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "install failed:\n${out}${err}")
endif()

file(GLOB libs RELATIVE "${PREFIX}/lib" "${PREFIX}/lib/*.so*")
list(FILTER libs INCLUDE REGEX "\\.so\\.[0-9]+$|\\.so\\.0debian$")
list(SORT libs)
message("bundled: ${libs}")
set(expected libacl.so.1 libcrypto.so.3 libddsc.so.0debian libgcc_s.so.1 libiceoryx_binding_c.so.2
    libiceoryx_hoofs.so.2 libiceoryx_platform.so.2 libiceoryx_posh.so.2 libssl.so.3 libstdc++.so.6)
if(NOT libs STREQUAL expected)
  message(FATAL_ERROR "lib/ holds ${libs}\nexpected ${expected}")
endif()
foreach(l IN LISTS libs)
  execute_process(COMMAND ${READELF} -h "${PREFIX}/lib/${l}" OUTPUT_VARIABLE hdr)
  if(MULTIARCH MATCHES "^aarch64" AND NOT hdr MATCHES "AArch64")
    message(FATAL_ERROR "${l} is not an AArch64 library")
  elseif(MULTIARCH MATCHES "^x86_64" AND NOT hdr MATCHES "X86-64")
    message(FATAL_ERROR "${l} is not an x86-64 library")
  endif()
endforeach()

# Cyclone's DDS Security plugins are dlopened (no NEEDED names them): they must be bundled too.
foreach(p libdds_security_auth.so libdds_security_ac.so libdds_security_crypto.so)
  if(NOT EXISTS "${PREFIX}/lib/${p}")
    message(FATAL_ERROR "the DDS Security plugin ${p} is not bundled in lib/")
  endif()
  execute_process(COMMAND ${READELF} -h "${PREFIX}/lib/${p}" OUTPUT_VARIABLE hdr)
  if((MULTIARCH MATCHES "^aarch64" AND NOT hdr MATCHES "AArch64") OR (MULTIARCH MATCHES "^x86_64" AND NOT hdr MATCHES "X86-64"))
    message(FATAL_ERROR "${p} is not a ${MULTIARCH} library")
  endif()
endforeach()

# DT_RPATH, not RUNPATH: only RPATH is also searched for the dependencies of libddsc's dependencies.
execute_process(COMMAND ${READELF} -d "${PREFIX}/bin/pointactd" OUTPUT_VARIABLE dyn)
if(NOT dyn MATCHES "\\(RPATH\\)[^\n]*\\[\\$ORIGIN/\\.\\./lib\\]")
  message(FATAL_ERROR "installed pointactd lacks DT_RPATH [$ORIGIN/../lib]:\n${dyn}")
endif()

set(ENV{LD_LIBRARY_PATH} "")
if(CROSS)
  set(run /usr/bin/qemu-aarch64-static -L /usr/aarch64-linux-gnu)
else()
  set(run "")
  # Every non-glibc library must resolve inside the tree, not from the host's Debian packages.
  execute_process(COMMAND ldd "${PREFIX}/bin/pointactd" OUTPUT_VARIABLE ldd_out RESULT_VARIABLE rc)
  message("${ldd_out}")
  string(REGEX MATCHALL "(libddsc|libiceoryx|libssl|libcrypto|libacl|libstdc|libgcc_s)[^\n]*" resolved "${ldd_out}")
  foreach(r IN LISTS resolved)
    if(NOT r MATCHES "=> ${PREFIX}/")
      message(FATAL_ERROR "resolved outside the install tree: ${r}")
    endif()
  endforeach()
endif()
execute_process(COMMAND ${run} "${PREFIX}/bin/pointactd" --version RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}${err}")
if(NOT rc EQUAL 0 OR NOT out MATCHES "^pointactd ")
  message(FATAL_ERROR "pointactd --version from the install tree failed (rc ${rc})")
endif()
execute_process(COMMAND ${run} "${PREFIX}/bin/pointactd" --self-check --dds-domain 75
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}${err}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "pointactd --self-check from the install tree failed (rc ${rc})")
endif()
# pointact-arm ships in the same tree, on the same bundled libraries.
execute_process(COMMAND ${run} "${PREFIX}/bin/pointact-arm" --config "${PREFIX}/share/pointact/pointact-arm.yaml" --check
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}${err}")
if(NOT rc EQUAL 0 OR NOT out MATCHES "pointact-arm: check passed")
  message(FATAL_ERROR "pointact-arm --check from the install tree failed (rc ${rc})")
endif()
