// Opening a --dataset spec for the commands that map (map, slam, localize):
// "synth:SEED[:FRAMES]" reads the "synth" config section (image size, noise,
// scene, odometry) so that tiny or custom rooms need no folder; any other
// spec goes through open_dataset (core/data/open_dataset.h).
#pragma once
#include <memory>
#include <string>

#include "core/base/config.h"
#include "core/data/dataset.h"

namespace higs::cli {

// synth_config gets the effective "synth" section for synth: specs (else
// stays null). Utterances are off; simulated VL features only with
// `features` (map with semantics) and the config's synth.features.
std::unique_ptr<Dataset> open_cli_dataset(const std::string& spec, const Json& doc, Json& synth_config,
                                          bool features = false);

// The file or folder a spec reads ("" for synth: specs), so that outputs
// can be checked against it.
std::string dataset_path_of(const std::string& spec);

}  // namespace higs::cli
