higs_add_library(higs_slam ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(higs_slam PUBLIC higs_models)
