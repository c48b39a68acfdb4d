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

# Memory allocator of the executables. Tensor work frees and re-allocates
# buffers of tens to hundreds of MB (a 64-d sparse level queried at 200k
# points returns 100 MB); glibc maps every block above 32 MiB afresh, and
# each new page then costs a fault and a zeroing (expensive on virtual
# machines). jemalloc, configured in cmake/jemalloc_conf.c to keep freed
# extents of any size, reuses them (PyTorch's CPU performance guide
# recommends jemalloc or tcmalloc). Measured in bench_query (2 threads):
# sparse forward 1.2 -> 9.2 Mpts/s, the whole benchmark 54 s -> 17 s, with
# mapping and meshing unchanged. tcmalloc gave the same query speed-up but
# slowed the k-d tree searches of the mesh evaluation by half. Sanitizer
# builds keep the system allocator (ASan replaces malloc itself).
set(HIGS_ALLOCATOR "jemalloc" CACHE STRING "Allocator of the executables: jemalloc or system")
set_property(CACHE HIGS_ALLOCATOR PROPERTY STRINGS jemalloc system)
set(HIGS_USE_JEMALLOC OFF)
if(HIGS_ALLOCATOR STREQUAL "jemalloc" AND NOT HIGS_SANITIZE AND NOT HIGS_FUZZ)
  find_package(PkgConfig QUIET)
  if(PKG_CONFIG_FOUND)
    pkg_check_modules(JEMALLOC QUIET IMPORTED_TARGET jemalloc)
  endif()
  if(JEMALLOC_FOUND)
    set(HIGS_USE_JEMALLOC ON)
  else()
    message(WARNING "HIGS_ALLOCATOR=jemalloc but jemalloc was not found "
      "(Debian: libjemalloc-dev); the executables use the system allocator")
  endif()
elseif(NOT HIGS_ALLOCATOR MATCHES "^(jemalloc|system)$")
  message(FATAL_ERROR "HIGS_ALLOCATOR must be jemalloc or system, not '${HIGS_ALLOCATOR}'")
endif()

# An executable built into build/bin: higs_add_executable(name SOURCES ... PLAIN ...)
function(higs_add_executable name)
  add_executable(${name})
  higs_target_sources(${name} ${ARGN})
  higs_target_defaults(${name})
  if(HIGS_USE_JEMALLOC)
    # Linked first-hand so that it replaces malloc process-wide; the options
    # are compiled into each executable (jemalloc reads them at start-up).
    target_sources(${name} PRIVATE ${CMAKE_SOURCE_DIR}/cmake/jemalloc_conf.c)
    set_source_files_properties(${CMAKE_SOURCE_DIR}/cmake/jemalloc_conf.c TARGET_DIRECTORY ${name}
      PROPERTIES SKIP_PRECOMPILE_HEADERS ON SKIP_UNITY_BUILD_INCLUSION ON)
    target_link_options(${name} PRIVATE "LINKER:--no-as-needed")
    target_link_libraries(${name} PRIVATE PkgConfig::JEMALLOC)
    target_compile_definitions(${name} PRIVATE HIGS_LINKED_JEMALLOC=1)
  endif()
endfunction()
