#include "cli/common/sdf_map_input.h"

#include <spdlog/spdlog.h>

#include "cli/common/weights.h"
#include "models/decoders/sdf_decoder.h"

namespace higs::cli {

void SdfMapInput::add_options(CLI::App* cmd, bool map_required) {
  auto* m = cmd->add_option("--map", map, "SDF map file (.higs)")->check(CLI::ExistingFile);
  if (map_required) m->required();
  cmd->add_option("--decoder", decoder,
                  "SDF decoder weights (default: weights/sdf_decoder.pt beside the build, "
                  "or $HIGS_WEIGHTS_DIR/sdf_decoder.pt)")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--allow-other-decoder", allow_other_decoder,
                "Use the decoder even if the map was optimised with another one");
}

std::string SdfMapInput::decoder_path() const {
  return decoder.empty() ? default_weights_path("sdf_decoder.pt") : decoder;
}

SdfMap SdfMapInput::load() const {
  const std::string dec = decoder_path();
  SdfDecoder d = load_sdf_decoder(dec);
  d->eval();
  SdfMap out = load_sdf_map(map, d, allow_other_decoder);
  for (auto& s : out.submaps) s.field->eval();
  const auto& spec = out.submaps[0].field->grid()->spec();
  spdlog::info("map '{}': {} submap(s), {} levels, {} feature bytes, decoder '{}'", map, out.num_submaps(),
               spec.num_levels(), out.grid_bytes(), dec);
  return out;
}

Json SdfMapInput::to_json() const {
  return {{"map", map}, {"decoder", decoder_path()}, {"allow_other_decoder", allow_other_decoder}};
}

}  // namespace higs::cli
