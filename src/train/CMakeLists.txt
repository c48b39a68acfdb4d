higs_add_library(higs_train ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(higs_train PUBLIC higs_slam)
