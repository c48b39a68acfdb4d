higs_add_library(higs_core ${CMAKE_CURRENT_SOURCE_DIR})
target_precompile_headers(higs_core PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/torch_pch.h)
target_compile_definitions(higs_core PUBLIC
  HIGS_VERSION="${PROJECT_VERSION}" HIGS_GIT_HASH="${HIGS_GIT_HASH}")
target_include_directories(higs_core SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
target_link_libraries(higs_core PUBLIC
  ${TORCH_LIBRARIES} Eigen3::Eigen ${OpenCV_LIBS} ${PCL_LIBRARIES}
  nlohmann_json::nlohmann_json spdlog::spdlog Threads::Threads)
