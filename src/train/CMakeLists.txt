# higs_train: pre-training. Sub-folders: common (checkpoints, training
# rooms), decoder (App. B.1), encoder (App. B.2).
higs_add_library(higs_train
  SOURCES
    common/checkpoint_file.cpp common/training_rooms.cpp common/vl_training_rooms.cpp
    decoder/decoder_training.cpp decoder/decoder_training_config.cpp
    decoder/vl_decoder_training.cpp
    encoder/encoder_training.cpp encoder/encoder_training_config.cpp
    encoder/vl_encoder_training.cpp)
target_link_libraries(higs_train PUBLIC higs_slam)
