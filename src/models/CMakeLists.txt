higs_add_library(higs_models ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(higs_models PUBLIC higs_core)
