# higs_models: the learned parts. Sub-folders: io (weight files), decoders,
# encoders, fields (grid + decoder = a queryable map), baselines, export.
higs_add_library(higs_models
  SOURCES
    io/module_file.cpp
    decoders/sdf_decoder.cpp
    encoders/sdf_encoder.cpp
    fields/fused_sdf_field.cpp fields/sdf_field.cpp fields/sdf_map_io.cpp fields/sdf_map_mesh.cpp
    baselines/isdf_mlp.cpp
    export/torchscript_export.cpp)
target_link_libraries(higs_models PUBLIC higs_core)
