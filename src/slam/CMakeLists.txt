# higs_slam: the algorithms that build maps. Sub-folders: sdf (rays, samples,
# costs, the fit loop), semantics (feature lifting, the VL cost and grid), mapping (Algorithm 1), tracking (pose corrections,
# frame tracking, odometry sources, PCL registration), submaps (growing
# grids, the active submap), alignment (Algorithm 2 and its ICP baseline),
# system (local SLAM, SLAM and localisation runs), baselines (TSDF, MLP).
higs_add_library(higs_slam
  SOURCES
    sdf/fused_sdf_cost.cpp sdf/observed_grid.cpp sdf/ray_bank.cpp sdf/row_adam.cpp sdf/sdf_fit.cpp sdf/sdf_loss.cpp sdf/sdf_sampling.cpp
    semantics/feature_bank.cpp semantics/feature_lifting.cpp semantics/fused_vl_cost.cpp semantics/vl_encoder_init.cpp semantics/vl_loss.cpp semantics/vl_mapping.cpp
    mapping/grid_builder.cpp mapping/local_mapper.cpp
    mapping/sdf_encoder_init.cpp mapping/sdf_map_run.cpp
    tracking/frame_tracker.cpp tracking/odometry_source.cpp tracking/trust_region.cpp
    submaps/active_submap.cpp submaps/grid_growth.cpp
    alignment/submap_overlap.cpp alignment/submap_alignment.cpp
    system/local_slam.cpp system/slam_run.cpp
    baselines/mlp_mapper.cpp baselines/tsdf_fusion.cpp
  PLAIN
    alignment/submap_icp.cpp)
target_link_libraries(higs_slam PUBLIC higs_models PRIVATE higs_slam_icp)

# PCL's registration module lives in its own small library (tracking/
# point_icp.cpp, no torch): its components carry VTK/Qt compile options
# (-fPIC, Qt defines) that must not reach the torch units, whose
# precompiled header was built without them.
add_library(higs_slam_icp STATIC tracking/point_icp.cpp)
target_include_directories(higs_slam_icp PUBLIC ${CMAKE_SOURCE_DIR}/src)
target_include_directories(higs_slam_icp SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(higs_slam_icp PRIVATE ${PCL_REGISTRATION_LIBRARIES} ${PCL_FEATURES_LIBRARIES}
  ${PCL_FILTERS_LIBRARIES} ${PCL_SEARCH_LIBRARIES} ${PCL_KDTREE_LIBRARIES} ${PCL_COMMON_LIBRARIES}
  PUBLIC nlohmann_json::nlohmann_json Eigen3::Eigen)
higs_target_defaults(higs_slam_icp)
# GCC 12 flags PCL's own inlined Eigen code (array-bounds false positives).
target_compile_options(higs_slam_icp PRIVATE -Wno-array-bounds -Wno-stringop-overflow -Wno-maybe-uninitialized)
