#include "cli/common/dataset_input.h"

#include "core/data/open_dataset.h"
#include "core/data/synth_dataset.h"

namespace higs::cli {

std::unique_ptr<Dataset> open_cli_dataset(const std::string& spec, const Json& doc, Json& synth_config,
                                          bool features) {
  const auto synth = parse_synth_spec(spec);
  if (!synth) return open_dataset(spec);
  SynthDatasetConfig c = SynthDatasetConfig::from_json(doc.value("synth", Json::object()), "synth");
  c.seed = synth->seed;
  if (synth->frames > 0) c.frames = synth->frames;
  c.features = c.features && features;  // only a map with semantics reads them
  c.utterances = false;
  c.validate("synth");
  synth_config = c.to_json();
  return std::make_unique<SynthDataset>(c);
}

std::string dataset_path_of(const std::string& spec) {
  if (parse_synth_spec(spec)) return "";
  // "kind:PATH" (open_dataset's kinds are lower-case words) or a bare path.
  const auto colon = spec.find(':');
  if (colon != std::string::npos && colon > 0 &&
      spec.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_-") == colon) {
    return spec.substr(colon + 1);
  }
  return spec;
}

}  // namespace higs::cli
