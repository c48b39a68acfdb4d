# higs_core: everything below the models. Sub-folders, lowest first (a
# folder includes only itself and those above it in this list):
# base, geometry, sensor, mesh, io, grid, map, synth, data, viz.
higs_add_library(higs_core
  SOURCES
    base/runtime.cpp base/tensor_check.cpp
    geometry/eigen_bridge.cpp geometry/lie.cpp
    sensor/camera.cpp
    mesh/marching_cubes.cpp mesh/mesh_metrics.cpp mesh/mesh_ops.cpp mesh/mesh_sampling.cpp
    io/image_io.cpp io/npy_io.cpp io/ply_read.cpp io/ply_write.cpp io/point_table_io.cpp
    grid/grid_allocation.cpp grid/grid_query.cpp grid/grid_query_reference.cpp grid/hierarchical_grid.cpp
    grid/kernels/grid_query_cpu.cpp
    map/grid_codec.cpp map/map_file.cpp
    viz/dataset_preview.cpp viz/mesh_render.cpp viz/mesh_render_view.cpp viz/sdf_slice.cpp
    synth/depth_noise.cpp synth/lidar.cpp synth/mesh.cpp synth/raycast.cpp synth/render.cpp
    synth/render_config.cpp synth/sdf.cpp synth/semantics.cpp synth/semantics_text.cpp synth/trajectory.cpp
    data/dataset_util.cpp data/kitti.cpp data/open_dataset.cpp data/replica.cpp data/rgbd_files.cpp
    data/scannet.cpp data/seven_scenes.cpp data/synth_dataset.cpp data/synth_folder.cpp
    data/synth_writer.cpp data/tum.cpp
  PLAIN
    base/clock.cpp base/config.cpp base/file_util.cpp base/memory_budget.cpp base/output_paths.cpp
    base/progress.cpp
    geometry/trajectory.cpp geometry/trajectory_metrics.cpp
    grid/grid_spec.cpp
    mesh/marching_cubes_table.cpp
    io/image_write.cpp io/zip_check.cpp viz/box_plot.cpp viz/grounding_plot.cpp viz/line_plot.cpp viz/trajectory_plot.cpp
    synth/geometry.cpp synth/objects.cpp synth/odometry.cpp synth/outdoor.cpp synth/outdoor_config.cpp
    synth/referring.cpp synth/referring_generate.cpp synth/referring_io.cpp synth/scene.cpp
    synth/scene_config.cpp synth/trajectory_config.cpp)

# Only this generated file changes with the commit hash; it is refreshed at
# every build (cmake/GitVersion.cmake) and once now so that it exists.
set(version_out ${CMAKE_CURRENT_BINARY_DIR}/base/version.cpp)
set(higs_version_args -DSRC=${CMAKE_SOURCE_DIR} -DVERSION=${PROJECT_VERSION}
  -DIN=${CMAKE_CURRENT_SOURCE_DIR}/base/version.cpp.in -DOUT=${version_out}
  -P ${CMAKE_SOURCE_DIR}/cmake/GitVersion.cmake)
execute_process(COMMAND ${CMAKE_COMMAND} ${higs_version_args})
add_custom_target(higs_git_version COMMAND ${CMAKE_COMMAND} ${higs_version_args}
  BYPRODUCTS ${version_out} VERBATIM)
add_dependencies(higs_core higs_git_version)
higs_target_sources(higs_core PLAIN ${version_out})

# PCL (mesh/mesh_metrics.cpp only) stays private; OpenCV is public while the
# viz headers hand out cv::Mat images.
target_include_directories(higs_core SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(higs_core
  PUBLIC ${TORCH_LIBRARIES} Eigen3::Eigen ${OpenCV_LIBS} nlohmann_json::nlohmann_json
         spdlog::spdlog Threads::Threads
  PRIVATE ${PCL_COMMON_LIBRARIES} ${PCL_KDTREE_LIBRARIES} ZLIB::ZLIB)
