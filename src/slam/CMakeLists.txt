# higs_slam: the algorithms that build maps. Sub-folders: sdf (rays, samples,
# costs, the fit loop), mapping (Algorithm 1), baselines (TSDF, MLP).
higs_add_library(higs_slam
  SOURCES
    sdf/observed_grid.cpp sdf/ray_bank.cpp sdf/sdf_fit.cpp sdf/sdf_loss.cpp sdf/sdf_sampling.cpp
    mapping/grid_builder.cpp mapping/local_mapper.cpp
    mapping/sdf_encoder_init.cpp mapping/sdf_map_run.cpp
    baselines/mlp_mapper.cpp baselines/tsdf_fusion.cpp)
target_link_libraries(higs_slam PUBLIC higs_models)
