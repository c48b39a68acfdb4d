# higs_models: the learned parts. Sub-folders: io (weight files), decoders,
# encoders, fields (grid + decoder = a queryable map), grounding (text ->
# boxes), baselines, export.
higs_add_library(higs_models
  SOURCES
    io/module_file.cpp
    decoders/sdf_decoder.cpp decoders/sdf_decoder_kernel.cpp decoders/vl_decoder.cpp
    encoders/sdf_encoder.cpp encoders/fpt_block.cpp encoders/vl_encoder.cpp
    fields/fused_sdf_field.cpp fields/sdf_field.cpp fields/sdf_map_io.cpp fields/sdf_map_mesh.cpp
    fields/vl_field.cpp
    grounding/free_grounding.cpp grounding/box_ops.cpp grounding/grounding_loss.cpp
    grounding/grounding_config.cpp grounding/text_encoder.cpp grounding/grounding_encoder.cpp
    grounding/grounding_decoder.cpp grounding/candidate_comparison.cpp grounding/grounding_scene.cpp grounding/grounding_net.cpp
    grounding/surface_queries.cpp grounding/similarity_prior.cpp grounding/relational_grounding.cpp
    grounding/anchor_front.cpp
    baselines/isdf_mlp.cpp
    export/torchscript_export.cpp
  PLAIN
    grounding/hungarian.cpp grounding/text_tokenizer.cpp grounding/spatial_query.cpp)
target_link_libraries(higs_models PUBLIC higs_core)
