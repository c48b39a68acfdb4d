# Common settings for every project target: C++17, warnings, and the
# precompiled LibTorch header (compiling torch headers costs ~15 s per unit).
function(higs_target_defaults target)
  target_compile_features(${target} PUBLIC cxx_std_17)
  set_target_properties(${target} PROPERTIES CXX_EXTENSIONS OFF)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wno-unused-parameter)
  if(NOT target STREQUAL "higs_core")
    target_precompile_headers(${target} REUSE_FROM higs_core)
  endif()
endfunction()

# One static library per src/ folder; every .cpp of the folder belongs to it.
function(higs_add_library name dir)
  file(GLOB sources CONFIGURE_DEPENDS ${dir}/*.cpp)
  add_library(${name} STATIC ${sources})
  target_include_directories(${name} PUBLIC ${CMAKE_SOURCE_DIR}/src)
  higs_target_defaults(${name})
endfunction()

# An executable built into build/bin.
function(higs_add_executable name)
  add_executable(${name} ${ARGN})
  higs_target_defaults(${name})
endfunction()
