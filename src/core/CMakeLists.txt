higs_add_library(higs_core ${CMAKE_CURRENT_SOURCE_DIR})
target_precompile_headers(higs_core PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/torch_pch.h)
# Only this generated file changes with the commit hash; it is refreshed at
# every build (cmake/GitVersion.cmake) and once now so that it exists.
set(higs_version_args -DSRC=${CMAKE_SOURCE_DIR} -DVERSION=${PROJECT_VERSION}
  -DIN=${CMAKE_CURRENT_SOURCE_DIR}/version.cpp.in -DOUT=${CMAKE_CURRENT_BINARY_DIR}/version.cpp
  -P ${CMAKE_SOURCE_DIR}/cmake/GitVersion.cmake)
execute_process(COMMAND ${CMAKE_COMMAND} ${higs_version_args})
add_custom_target(higs_git_version COMMAND ${CMAKE_COMMAND} ${higs_version_args}
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/version.cpp VERBATIM)
add_dependencies(higs_core higs_git_version)
target_sources(higs_core PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/version.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
target_include_directories(higs_core SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
target_link_libraries(higs_core PUBLIC
  ${TORCH_LIBRARIES} Eigen3::Eigen ${OpenCV_LIBS} ${PCL_LIBRARIES}
  nlohmann_json::nlohmann_json spdlog::spdlog Threads::Threads)
