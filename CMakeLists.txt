cmake_minimum_required(VERSION 3.18)
# C is required: PCL's config pulls in VTK, which needs MPI's C bindings.
project(higs VERSION 0.1.0 LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(HIGS_BUILD_TESTS "Build the GoogleTest suite" ON)
option(HIGS_BUILD_BENCH "Build the benchmarks in tools/bench" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# Any LibTorch works (CPU or CUDA): point CMAKE_PREFIX_PATH at it.
find_package(Torch REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(PCL REQUIRED COMPONENTS common kdtree search features filters registration)
find_package(nlohmann_json 3 REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)
# at::parallel_for is a header template: without OpenMP's flags our own
# kernels (grid query, optimiser, marching cubes, ray casting) compile it to
# a serial loop even though LibTorch's own ops run on every thread.
find_package(OpenMP REQUIRED COMPONENTS CXX)

include(cmake/HigsTarget.cmake)

# One static library per src/ folder: core <- models <- slam, train.
foreach(lib core models slam train)
  if(EXISTS ${CMAKE_SOURCE_DIR}/src/${lib}/CMakeLists.txt)
    add_subdirectory(src/${lib})
  endif()
endforeach()
add_subdirectory(tools)

if(HIGS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
