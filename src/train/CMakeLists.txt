# higs_train: pre-training. Sub-folders: common (checkpoints, training
# rooms, the distributed engine), decoder (App. B.1), encoder (App. B.2),
# grounding (Sec. 3.3.1, App. B.3).
higs_add_library(higs_train
  SOURCES
    common/checkpoint_file.cpp common/training_rooms.cpp common/vl_training_rooms.cpp
    decoder/decoder_training.cpp decoder/decoder_training_config.cpp
    decoder/vl_decoder_training.cpp
    encoder/encoder_training.cpp encoder/encoder_training_config.cpp
    encoder/vl_encoder_training.cpp
    grounding/grounding_rooms.cpp grounding/grounding_eval.cpp grounding/grounding_training.cpp
    grounding/grounding_training_config.cpp)
target_link_libraries(higs_train PUBLIC higs_slam higs_train_distributed)

# The c10d process group (Gloo) in its own small library: its headers pull
# in Gloo's, which no other unit needs.
add_library(higs_train_distributed STATIC common/distributed.cpp)
target_include_directories(higs_train_distributed PUBLIC ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(higs_train_distributed PUBLIC higs_core)
higs_target_defaults(higs_train_distributed)
