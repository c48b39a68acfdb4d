find_package(GTest REQUIRED)
include(GoogleTest)

# Test support: main() with the executables' process settings, plus the
# header-only fixtures (support/*.h).
add_library(higs_test_support STATIC)
higs_target_sources(higs_test_support PLAIN support/test_main.cpp)
target_include_directories(higs_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(higs_test_support PUBLIC higs_core GTest::gtest)
target_compile_definitions(higs_test_support PUBLIC
  HIGS_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
  HIGS_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
higs_target_defaults(higs_test_support)

# One test executable per library: tests/<lib>/... -> test_<lib>. Each test
# still runs in its own process under CTest (gtest_discover_tests).
function(higs_add_test_executable name link)
  higs_add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE ${link} higs_test_support)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120)
endfunction()

higs_add_test_executable(test_core higs_core
  SOURCES
    core/base/runtime_test.cpp
    core/geometry/lie_test.cpp
    core/sensor/camera_test.cpp
    core/mesh/marching_cubes_test.cpp core/mesh/mesh_metrics_test.cpp
    core/io/image_io_test.cpp core/io/npy_io_test.cpp core/io/ply_io_test.cpp core/io/zip_check_test.cpp
    core/grid/grid_query_test.cpp core/grid/hierarchical_grid_test.cpp
    core/map/grid_codec_test.cpp core/map/map_file_test.cpp
    core/viz/mesh_render_test.cpp core/viz/sdf_slice_test.cpp
    core/synth/lidar_test.cpp core/synth/render_test.cpp core/synth/scene_test.cpp core/synth/semantics_test.cpp
    core/data/kitti_test.cpp core/data/open_dataset_test.cpp core/data/replica_test.cpp
    core/data/scannet_test.cpp core/data/seven_scenes_test.cpp core/data/synth_dataset_test.cpp
    core/data/synth_folder_test.cpp core/data/tum_test.cpp
  PLAIN
    core/base/config_test.cpp core/base/output_paths_test.cpp
    core/geometry/trajectory_metrics_test.cpp core/geometry/trajectory_test.cpp
    core/viz/box_plot_test.cpp core/viz/line_plot_test.cpp
    core/synth/odometry_test.cpp core/synth/referring_test.cpp)

higs_add_test_executable(test_models higs_models
  SOURCES
    models/baselines/isdf_mlp_test.cpp
    models/decoders/sdf_decoder_kernel_test.cpp
    models/encoders/sdf_encoder_test.cpp models/encoders/fpt_block_test.cpp models/encoders/vl_encoder_test.cpp
    models/grounding/free_grounding_test.cpp models/grounding/box_ops_test.cpp
    models/grounding/candidate_comparison_test.cpp models/grounding/grounding_scene_test.cpp
    models/grounding/grounding_loss_test.cpp models/grounding/grounding_net_test.cpp
    models/grounding/similarity_prior_test.cpp models/grounding/relational_grounding_test.cpp
    models/grounding/anchor_front_test.cpp
    models/export/torchscript_export_test.cpp
    models/fields/fused_sdf_field_test.cpp models/fields/vl_field_test.cpp
  PLAIN
    models/grounding/hungarian_test.cpp models/grounding/text_tokenizer_test.cpp
    models/grounding/spatial_query_test.cpp)

higs_add_test_executable(test_slam higs_slam
  SOURCES
    slam/sdf/fused_sdf_cost_test.cpp slam/sdf/row_adam_test.cpp slam/sdf/sdf_fit_test.cpp slam/sdf/sdf_loss_test.cpp slam/sdf/sdf_sampling_test.cpp
    slam/semantics/feature_lifting_test.cpp slam/semantics/fused_vl_cost_test.cpp slam/semantics/joint_mapping_test.cpp
    slam/mapping/grid_builder_test.cpp slam/mapping/local_mapper_test.cpp
    slam/mapping/sdf_encoder_init_test.cpp
    slam/tracking/frame_tracker_test.cpp slam/tracking/point_icp_test.cpp slam/tracking/trust_region_test.cpp
    slam/submaps/active_submap_test.cpp slam/submaps/grid_growth_test.cpp
    slam/alignment/submap_alignment_test.cpp slam/alignment/submap_overlap_test.cpp
    slam/baselines/mlp_mapper_test.cpp slam/baselines/tsdf_fusion_test.cpp
  PLAIN
    slam/alignment/submap_icp_test.cpp)

higs_add_test_executable(test_train higs_train
  SOURCES
    train/decoder/decoder_training_test.cpp train/encoder/encoder_training_test.cpp
    train/grounding/grounding_eval_test.cpp train/grounding/grounding_training_test.cpp)

# End-to-end: runs the executables and checks what they write.
higs_add_test_executable(test_integration higs_cli
  SOURCES
    integration/align_cli_test.cpp integration/configs_test.cpp integration/export_cli_test.cpp integration/map_cli_test.cpp
    integration/grounding_cli_test.cpp
    integration/reliability_cli_test.cpp integration/render_cli_test.cpp integration/sdf_cli_test.cpp
    integration/slam_cli_test.cpp
    integration/synth_cli_test.cpp integration/vl_cli_test.cpp
  PLAIN
    integration/cli_test.cpp)
add_dependencies(test_integration higs_infer higs_train_exe)

# Parser fuzzing: the seeded-mutation corpus replay runs in every test run;
# with clang and -DHIGS_FUZZ=ON each parser also gets a libFuzzer executable
# fuzz_<name> (tests/fuzz/libfuzzer_main.cpp).
higs_add_test_executable(test_fuzz higs_models
  SOURCES fuzz/fuzz_targets.cpp fuzz/fuzz_replay_test.cpp)
if(HIGS_FUZZ)  # option in cmake/HigsTarget.cmake
  foreach(target_name map_file ply npy point_text depth_png tum_poses kitti_poses seven_scenes_pose sdf_decoder_weights config_json)
    higs_add_executable(fuzz_${target_name} SOURCES fuzz/fuzz_targets.cpp fuzz/libfuzzer_main.cpp)
    target_link_libraries(fuzz_${target_name} PRIVATE higs_models)  # not the support library: libFuzzer has main()
    target_include_directories(fuzz_${target_name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(fuzz_${target_name} PRIVATE HIGS_FUZZ_TARGET="${target_name}")
    target_link_options(fuzz_${target_name} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()
