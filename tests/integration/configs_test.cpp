// The shipped configuration files load through their config structs (unknown
// keys would be errors) and hold the documented defaults.
#include <gtest/gtest.h>

#include "core/base/config.h"
#include "slam/alignment/submap_alignment.h"
#include "slam/mapping/sdf_map_run.h"
#include "slam/system/slam_run.h"
#include "train/decoder/decoder_training.h"
#include "train/decoder/vl_decoder_training.h"
#include "train/encoder/encoder_training.h"
#include "train/encoder/vl_encoder_training.h"
#include "train/grounding/grounding_training.h"

namespace higs {
namespace {

Json section(const std::string& file, const std::string& name) {
  return load_json_file(std::string(HIGS_SOURCE_DIR) + "/configs/" + file).at(name);
}

TEST(Configs, ShippedFilesLoadAndMatchTheDefaults) {
  const auto map = SdfMapRunConfig::from_json(section("map.json", "map"), "map");
  EXPECT_EQ(map.to_json(), SdfMapRunConfig{}.to_json());
  const auto dec = DecoderTrainingConfig::from_json(section("train_decoder.json", "train_decoder"), "train_decoder");
  EXPECT_EQ(dec.seeds().front(), 1000u);
  const auto vld = VlDecoderTrainingConfig::from_json(section("train_vl_decoder.json", "train_vl_decoder"),
                                                      "train_vl_decoder");
  EXPECT_EQ(vld.to_json(), VlDecoderTrainingConfig{}.to_json());
  const auto vle = VlEncoderTrainingConfig::from_json(section("train_vl_encoder.json", "train_vl_encoder"),
                                                      "train_vl_encoder");
  EXPECT_EQ(vle.to_json(), VlEncoderTrainingConfig{}.to_json());
  const auto enc = EncoderTrainingConfig::from_json(section("train_encoder.json", "train_encoder"), "train_encoder");
  EXPECT_EQ(enc.to_json(), EncoderTrainingConfig{}.to_json());
  const auto gr = GroundingTrainingConfig::from_json(section("train_grounding.json", "train_grounding"),
                                                     "train_grounding");
  EXPECT_EQ(gr.to_json(), GroundingTrainingConfig{}.to_json());
  const auto slam = SlamRunConfig::from_json(section("slam.json", "slam"), "slam");
  EXPECT_EQ(slam.to_json(), SlamRunConfig{}.to_json());
  const auto loc = LocalizeConfig::from_json(section("slam.json", "localize"), "localize");
  EXPECT_EQ(loc.to_json(), LocalizeConfig{}.to_json());
  const auto align = SubmapAlignmentConfig::from_json(section("align.json", "align"), "align");
  EXPECT_EQ(align.to_json(), SubmapAlignmentConfig{}.to_json());
}

}  // namespace
}  // namespace higs
