# Common settings for every project target and the functions that declare
# the libraries, executables and test executables.
#
# Build time is dominated by the LibTorch headers (torch/torch.h alone takes
# ~16 s to parse, ~8 s to load precompiled). So:
# - the torch headers are precompiled once, on the tiny higs_torch_pch target,
#   and reused by every target;
# - sources that never reach a torch header are listed as PLAIN: they skip
#   the precompiled header (and the unity batches) and build in ~1-3 s;
# - with HIGS_UNITY_BUILD (default ON) the torch sources of a target compile
#   in batches of HIGS_UNITY_BATCH files, so the precompiled header is loaded
#   once per batch instead of once per file. Turn it off when a single unit's
#   diagnostics matter; the sources are written to build either way.

option(HIGS_UNITY_BUILD "Compile torch sources in unity batches" ON)
set(HIGS_UNITY_BATCH 6 CACHE STRING "Sources per unity batch")
option(HIGS_WERROR "Treat compiler warnings as errors" OFF)
# AddressSanitizer + UndefinedBehaviorSanitizer on every project target
# (tools/test.sh --sanitize builds the core library and its tests this way).
option(HIGS_SANITIZE "Build with -fsanitize=address,undefined" OFF)
# libFuzzer executables for the parsers (tests/fuzz; clang only). Every
# target gets libFuzzer's coverage instrumentation so that the parsers in
# the libraries guide the fuzzer, not just the entry point.
option(HIGS_FUZZ "Build libFuzzer targets (clang only)" OFF)
if(HIGS_FUZZ AND NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "HIGS_FUZZ needs clang (CXX=clang++)")
endif()

add_library(higs_torch_pch OBJECT ${CMAKE_SOURCE_DIR}/cmake/torch_pch.cpp)
target_link_libraries(higs_torch_pch PRIVATE ${TORCH_LIBRARIES} Eigen3::Eigen
  nlohmann_json::nlohmann_json spdlog::spdlog)
target_precompile_headers(higs_torch_pch PRIVATE ${CMAKE_SOURCE_DIR}/cmake/torch_pch.h)

function(higs_target_defaults target)
  target_compile_features(${target} PUBLIC cxx_std_17)
  set_target_properties(${target} PROPERTIES CXX_EXTENSIONS OFF)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wno-unused-parameter)
  # OpenMP for at::parallel_for (see the top-level CMakeLists.txt); the same
  # flag on the precompiled header and on every unit that reuses it.
  target_link_libraries(${target} PUBLIC OpenMP::OpenMP_CXX)
  if(HIGS_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(HIGS_SANITIZE)
    target_compile_options(${target} PUBLIC -fsanitize=address,undefined -fno-omit-frame-pointer
      -fno-sanitize-recover=undefined)
    target_link_options(${target} PUBLIC -fsanitize=address,undefined)
  endif()
  if(HIGS_FUZZ)
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link)
    target_link_options(${target} PUBLIC -fsanitize=fuzzer-no-link)
  endif()
endfunction()
higs_target_defaults(higs_torch_pch)

# Adds SOURCES (torch units: precompiled header, unity batches) and PLAIN
# (units that include no torch header) to an existing target.
function(higs_target_sources target)
  cmake_parse_arguments(arg "" "" "SOURCES;PLAIN" ${ARGN})
  target_sources(${target} PRIVATE ${arg_SOURCES} ${arg_PLAIN})
  if(arg_SOURCES)
    target_precompile_headers(${target} REUSE_FROM higs_torch_pch)
  endif()
  if(arg_PLAIN)
    set_source_files_properties(${arg_PLAIN} TARGET_DIRECTORY ${target} PROPERTIES
      SKIP_PRECOMPILE_HEADERS ON SKIP_UNITY_BUILD_INCLUSION ON)
  endif()
  if(HIGS_UNITY_BUILD)
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON
      UNITY_BUILD_BATCH_SIZE ${HIGS_UNITY_BATCH} UNITY_BUILD_MODE BATCH)
  endif()
endfunction()

# One static library per src/ folder:
#   higs_add_library(name SOURCES a.cpp ... PLAIN b.cpp ...)
function(higs_add_library name)
  add_library(${name} STATIC)
  higs_target_sources(${name} ${ARGN})
  target_include_directories(${name} PUBLIC ${CMAKE_SOURCE_DIR}/src)
  higs_target_defaults(${name})
endfunction()

# An executable built into build/bin: higs_add_executable(name SOURCES ... PLAIN ...)
function(higs_add_executable name)
  add_executable(${name})
  higs_target_sources(${name} ${ARGN})
  higs_target_defaults(${name})
endfunction()
