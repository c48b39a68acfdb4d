# higs_cli: the executables' shared command code. Sub-folders: common
# (application frame, weights lookup, sidecars, map input), infer (the
# higs_infer subcommands), train (the higs_train subcommands).
add_library(higs_cli STATIC)
higs_target_sources(higs_cli
  SOURCES
    cli/common/app.cpp cli/common/dataset_input.cpp cli/common/sdf_map_input.cpp
    cli/common/trajectory_outputs.cpp cli/common/weights.cpp
    cli/infer/cmd_compact.cpp cli/infer/cmd_eval.cpp cli/infer/cmd_export.cpp cli/infer/cmd_localize.cpp cli/infer/cmd_map.cpp
    cli/infer/cmd_align.cpp cli/infer/cmd_ground.cpp cli/infer/cmd_mesh.cpp cli/infer/cmd_query.cpp cli/infer/cmd_render.cpp cli/infer/cmd_slam.cpp
    cli/infer/cmd_synth.cpp
    cli/train/cmd_train_decoder.cpp cli/train/cmd_train_encoder.cpp cli/train/cmd_train_grounding.cpp
    cli/train/training_sidecar.cpp
  PLAIN
    cli/common/commands.cpp cli/common/sidecar.cpp cli/infer/cmd_eval_traj.cpp)
target_include_directories(higs_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(higs_cli PUBLIC higs_train CLI11::CLI11)
higs_target_defaults(higs_cli)

# The training library is called higs_train too (src/train), so that
# executable's target is higs_train_exe; the binary is still build/bin/higs_train.
higs_add_executable(higs_infer PLAIN higs_infer.cpp)
higs_add_executable(higs_train_exe PLAIN higs_train.cpp)
set_target_properties(higs_train_exe PROPERTIES OUTPUT_NAME higs_train)
foreach(target higs_infer higs_train_exe)
  target_link_libraries(${target} PRIVATE higs_cli)
endforeach()

if(HIGS_BUILD_BENCH)
  add_subdirectory(bench)
endif()
