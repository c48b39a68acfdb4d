higs_add_library(higs_core ${CMAKE_CURRENT_SOURCE_DIR})
target_precompile_headers(higs_core PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/torch_pch.h)
# Only this generated file changes with the commit hash.
configure_file(version.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/version.cpp @ONLY)
target_sources(higs_core PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/version.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
target_include_directories(higs_core SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
target_link_libraries(higs_core PUBLIC
  ${TORCH_LIBRARIES} Eigen3::Eigen ${OpenCV_LIBS} ${PCL_LIBRARIES}
  nlohmann_json::nlohmann_json spdlog::spdlog Threads::Threads)
