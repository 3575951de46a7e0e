# Compiler settings for pointact's own targets. Third-party headers come in as SYSTEM (imported
# targets), so -Werror applies to our code only.

add_library(pointact_warnings INTERFACE)
target_compile_options(pointact_warnings INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Werror -Wshadow -Wnon-virtual-dtor -Wold-style-cast>
  $<$<COMPILE_LANGUAGE:C>:-Wall -Wextra -Werror>)

if(POINTACT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
if(POINTACT_FUZZ)  # libFuzzer's coverage in every library; the fuzz targets add its main
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# pointact_module(<target> [STATIC|INTERFACE] SOURCES ...): a library for one folder-module with
# our warning flags and its public include/ directory.
function(pointact_library target)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${target} STATIC ${ARG_SOURCES})
  add_library(pointact::${target} ALIAS ${target})
  target_include_directories(${target} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(${target} PUBLIC ${ARG_DEPS} PRIVATE pointact_warnings ${ARG_PRIVATE_DEPS})
endfunction()

# The git revision baked into --version output.
find_package(Git QUIET)
set(POINTACT_GIT_REVISION "unknown")
if(GIT_FOUND AND EXISTS "${PROJECT_SOURCE_DIR}/.git")
  execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --short=12 HEAD
                  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE _rev
                  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE _rc)
  if(_rc EQUAL 0 AND _rev)
    set(POINTACT_GIT_REVISION "${_rev}")
  endif()
endif()
