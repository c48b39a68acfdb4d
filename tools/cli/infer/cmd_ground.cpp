// higs_infer ground: grounding of a text query in a map with a VL field,
// by the SDF-guided grounding network (--model; Sec. 3.3.1), training-free
// (--method similarity; Sec. 3.3.2 of the paper), or by similarity's boxes
// in the order the network's proposals land on them (--method fused), or
// with the query's spatial relation measured on similarity's boxes
// (--method relational):
// boxes.json (ranked boxes) and ground.png (top view coloured by the
// network's vertex mask or by similarity, boxes drawn).
#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>

#include "cli/common/app.h"
#include "core/base/output_paths.h"
#include "cli/common/sdf_map_input.h"
#include "cli/common/weights.h"
#include "core/base/error.h"
#include "core/base/unit_rows.h"
#include "core/base/file_util.h"
#include "core/synth/semantics.h"
#include "core/viz/grounding_plot.h"
#include "models/decoders/vl_decoder.h"
#include "models/grounding/free_grounding.h"
#include "models/grounding/grounding_net.h"
#include "models/grounding/relational_grounding.h"
#include "models/grounding/similarity_prior.h"
#include "models/grounding/surface_queries.h"

namespace higs::cli {
namespace {

struct GroundOptions {
  SdfMapInput input;
  std::string text;
  std::string out;
  std::string vl_decoder;         // "" = weights/vl_decoder.pt
  double surface_voxel_m = 0.05;  // query points: vertices of the map's mesh at this spacing
  std::vector<double> truth;      // optional ground-truth box, 6 numbers
  std::string method;             // "" = network with --model, else relational
  std::string model;
  int max_boxes = 5;
};

std::vector<Eigen::Vector3f> ground_points_vector(const torch::Tensor& p) {
  const auto c = p.contiguous();
  const float* d = c.data_ptr<float>();
  std::vector<Eigen::Vector3f> out(static_cast<size_t>(c.size(0)));
  for (size_t i = 0; i < out.size(); ++i) out[i] = Eigen::Vector3f(d[3 * i], d[3 * i + 1], d[3 * i + 2]);
  return out;
}

// The map's VL field through the VL decoder of --vl-decoder (default the
// shipped one), checked against the decoder the map was made with; the path
// goes to `path`.
VlField ground_vl_field(const GroundOptions& o, const SdfMap& map, std::string* path) {
  *path = o.vl_decoder.empty() ? default_weights_path("vl_decoder.pt") : o.vl_decoder;
  VlField vl = sdf_map_vl_field(map, load_vl_decoder(*path), o.input.map, 0, o.input.allow_other_decoder);
  vl->eval();
  return vl;
}

std::vector<double> box_six(const torch::Tensor& box) {
  const auto b = box.to(torch::kFloat64).contiguous();
  return std::vector<double>(b.data_ptr<double>(), b.data_ptr<double>() + 6);
}

// The network's reading of one query: the map's fine VL level with its SDF
// features in, the proposals ranked by their confidence at the target's
// words out, each with its answer box. vl_decoder: the map's VL decoder when
// already loaded (else loaded here if the network reads decoded features).
struct NetworkRun {
  std::string model_path;
  GroundingScene scene;
  std::vector<GroundingAnswer> answers;  // best first
  std::vector<torch::Tensor> boxes;      // answer_box of each
};

NetworkRun run_network(const GroundOptions& o, const SdfMap& map, int max_answers, double nms_iou,
                       VlDecoder vl_decoder = nullptr) {
  NetworkRun out;
  out.model_path = o.model.empty() ? default_weights_path("grounding.pt") : o.model;
  GroundingNet net = load_grounding_net(out.model_path);
  if (net->config().vl_input != "decoded") {
    vl_decoder = nullptr;
  } else if (!vl_decoder) {
    std::string vl_path;
    vl_decoder = ground_vl_field(o, map, &vl_path)->decoder();
  }
  out.scene = net->input_scene(grounding_scene_from_map(map, "ground: '" + o.input.map + "'"), nullptr, vl_decoder);
  torch::NoGradGuard no_grad;
  const TokenBatch batch = net->tokenize({o.text});
  const GroundingPrediction last = net->forward(out.scene, batch).back();
  out.answers = ranked_proposals(last, batch, 0, max_answers, nms_iou);
  SdfField field = map.submaps[0].field;  // projects mask vertices onto the surface (answer_box)
  for (const auto& a : out.answers) out.boxes.push_back(net->answer_box(a, out.scene, &field));
  return out;
}

// The map's surface (mesh vertices at --surface-voxel inside the VL grid)
// and the VL field decoded there: what the training-free methods score.
struct SurfaceFeatures {
  std::string vl_path;
  VlDecoder vl_decoder{nullptr};
  torch::Tensor points;    // [N,3]
  torch::Tensor features;  // [N,D] as decoded (not normalised)
};

SurfaceFeatures surface_features(const GroundOptions& o, const SdfMap& map) {
  SurfaceFeatures out;
  VlField vl = ground_vl_field(o, map, &out.vl_path);
  out.vl_decoder = vl->decoder();
  out.points = vl_surface_points(map, vl, o.surface_voxel_m, "ground: the map '" + o.input.map + "'");
  out.features = vl->features_no_grad(out.points);
  return out;
}

// Training-free grounding of one query: the surface features scored
// against the text, grouped into boxes.
struct SimilarityRun {
  SurfaceFeatures surface;
  FreeGroundingResult result;
};

SimilarityRun run_similarity(const GroundOptions& o, const SdfMap& map, const FreeGroundingConfig& config) {
  const synth::SemanticTable table;
  const torch::Tensor text = table.text_embedding(o.text);  // a text without content words fails before meshing
  SimilarityRun out;
  out.surface = surface_features(o, map);
  out.result = ground_free(out.surface.points, out.surface.features, text, config);
  return out;
}

std::vector<float> float_vector(const torch::Tensor& t) {
  const auto c = t.to(torch::kFloat32).contiguous();
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

// The outputs of the point-based methods: boxes.json (with top1_iou against
// --truth), ground.png (the points coloured by `scores`, the first three
// boxes drawn), the effective config; then the folder is swapped in.
void write_point_outputs(const GroundOptions& o, Json result, const torch::Tensor& points, const torch::Tensor& scores,
                         const std::vector<GroundingPlotBox>& boxes, const std::optional<GroundingPlotBox>& truth,
                         Json config, StagedFolder& staged) {
  if (truth && !boxes.empty()) result["top1_iou"] = box_iou(boxes[0].min, boxes[0].max, truth->min, truth->max);
  write_file_atomic(staged.staged("boxes.json"), result.dump(2) + "\n");
  const std::vector<GroundingPlotBox> drawn(boxes.begin(), boxes.begin() + long(std::min<size_t>(3, boxes.size())));
  write_grounding_plot_png(staged.staged("ground.png"), ground_points_vector(points), float_vector(scores), drawn, truth,
                           {"\"" + o.text + "\"", 720});
  config["input"] = o.input.to_json();
  write_effective_config(staged.path(), config);
  staged.commit();
}

void run_ground_network(const GroundOptions& o, const SdfMap& map, const std::optional<GroundingPlotBox>& truth,
                        StagedFolder& staged) {
  const NetworkRun n = run_network(o, map, o.max_boxes, 0.5);
  Json boxes = Json::array();
  std::vector<GroundingPlotBox> drawn;
  for (size_t i = 0; i < n.answers.size(); ++i) {
    const GroundingAnswer& a = n.answers[i];
    const std::vector<double> v = box_six(n.boxes[i]);
    boxes.push_back({{"box", v}, {"head_box", box_six(a.box)}, {"score", a.confidence}, {"proposal", a.proposal}});
    if (drawn.size() < 3) drawn.push_back({{v[0], v[1], v[2]}, {v[3], v[4], v[5]}});
  }
  Json result = {{"text", o.text},
                 {"method", "network"},
                 {"model", n.model_path},
                 {"boxes", boxes},
                 {"vertices", n.scene.size()},
                 {"map", o.input.map}};
  if (truth && !drawn.empty()) result["top1_iou"] = box_iou(drawn[0].min, drawn[0].max, truth->min, truth->max);
  write_file_atomic(staged.staged("boxes.json"), result.dump(2) + "\n");
  write_grounding_plot_png(staged.staged("ground.png"), ground_points_vector(n.scene.coords),
                           float_vector(n.answers.front().vertex_probability), drawn, truth,
                           {"\"" + o.text + "\"", 720});
  write_effective_config(staged.path(), {{"ground", {{"method", "network"}, {"model", n.model_path}}},
                                         {"input", o.input.to_json()}});
  staged.commit();
  const auto& best = result["boxes"][0];
  std::printf("\"%s\": box %s confidence %.3f (network, %lld vertices)\n", o.text.c_str(), best["box"].dump().c_str(),
              best["score"].get<double>(), static_cast<long long>(n.scene.size()));
  spdlog::info("ground: {} boxes from the network over {} vertices -> '{}'", n.answers.size(), n.scene.size(), o.out);
}

// Similarity's boxes in the order of the network's proposals landing on
// them (models/grounding/similarity_prior.h: similarity knows the name, the
// network reads the relation).
void run_ground_fused(const GroundOptions& o, const SdfMap& map, const FreeGroundingConfig& config,
                      const SimilarityPriorConfig& prior_config, const std::optional<GroundingPlotBox>& truth,
                      StagedFolder& staged) {
  const SimilarityRun sim = run_similarity(o, map, config);
  const NetworkRun n =  // every proposal, the VL decoder similarity loaded
      run_network(o, map, std::numeric_limits<int>::max(), /*nms_iou=*/2.0, sim.surface.vl_decoder);
  Json boxes = Json::array();
  std::vector<GroundingPlotBox> drawn;
  for (const OrderedPriorBox& ob : order_by_network(n.boxes, sim.result.boxes, prior_config)) {
    if (int(boxes.size()) >= o.max_boxes) break;
    const GroundedBox& g = sim.result.boxes[ob.prior];
    Json b = g.to_json();
    b["similarity_rank"] = ob.prior;
    if (ob.proposal >= 0) {
      b["proposal"] = n.answers[size_t(ob.proposal)].proposal;
      b["confidence"] = n.answers[size_t(ob.proposal)].confidence;
      b["proposal_iou"] = ob.iou;
    }
    boxes.push_back(b);
    drawn.push_back({g.min, g.max});
  }
  Json result = {{"text", o.text},
                 {"method", "fused"},
                 {"model", n.model_path},
                 {"vl_decoder", sim.surface.vl_path},
                 {"boxes", boxes},
                 {"query_points", sim.surface.points.size(0)},
                 {"map", o.input.map},
                 {"config", config.to_json()},
                 {"prior", prior_config.to_json()}};
  write_point_outputs(o, result, sim.surface.points, sim.result.scores, drawn, truth,
                      {{"ground", config.to_json()}, {"ground_prior", prior_config.to_json()}}, staged);
  if (boxes.empty()) {
    std::printf("no box for \"%s\"\n", o.text.c_str());
  } else {
    std::printf("\"%s\": box %s (fused: similarity box %d, network proposal %s)\n", o.text.c_str(),
                boxes[0]["box"].dump().c_str(), boxes[0]["similarity_rank"].get<int>(),
                boxes[0].contains("proposal") ? boxes[0]["proposal"].dump().c_str() : "none on it");
  }
  spdlog::info("ground: {} boxes, similarity over {} surface points ordered by {} proposals -> '{}'", boxes.size(),
               sim.surface.points.size(0), n.answers.size(), o.out);
}

// Target, relation and anchors grounded on their own by similarity, the
// relation measured on the boxes (models/grounding/relational_grounding.h).
void run_ground_relational(const GroundOptions& o, const SdfMap& map, const FreeGroundingConfig& config,
                           const RelationalGroundingConfig& relational, const std::optional<GroundingPlotBox>& truth,
                           StagedFolder& staged) {
  const SurfaceFeatures surface = surface_features(o, map);
  const torch::Tensor& points = surface.points;
  const synth::SemanticTable table;
  const RelationalGroundingResult r =
      ground_relational(points, unit_rows(surface.features), o.text,
                        [&](const std::string& phrase) { return table.text_embedding(phrase); }, config, relational);
  Json boxes = Json::array();
  std::vector<GroundingPlotBox> drawn;
  for (size_t k = 0; k < r.boxes.size() && int(k) < o.max_boxes; ++k) {
    Json b = r.boxes[k].to_json();
    if (r.applied) b["fit"] = r.fit[k];
    boxes.push_back(b);
    drawn.push_back({r.boxes[k].min, r.boxes[k].max});
  }
  Json anchors = Json::array();
  for (size_t k = 0; k < r.anchors.size(); ++k) {
    anchors.push_back({{"text", r.query.anchors[k]}, {"box", r.anchors[k].to_json()["box"]}});
  }
  if (!anchors.empty() && is_side_relation(r.query.relation)) {
    // The direction the anchor faces, [x, y]; null when no cue decided.
    anchors[0]["front"] = r.anchor_front.squaredNorm() > 0 ? Json{r.anchor_front.x(), r.anchor_front.y()} : Json();
  }
  Json result = {{"text", o.text},
                 {"method", "relational"},
                 {"relation", r.query.relation},
                 {"relation_words", r.query.relation_words},
                 {"target", r.query.target},
                 {"anchors", anchors},
                 {"relation_applied", r.applied},
                 {"boxes", boxes},
                 {"query_points", points.size(0)},
                 {"map", o.input.map},
                 {"vl_decoder", surface.vl_path},
                 {"config", config.to_json()},
                 {"relational", relational.to_json()}};
  write_point_outputs(o, result, points, r.scores, drawn, truth,
                      {{"ground", config.to_json()}, {"ground_relational", relational.to_json()}}, staged);
  if (boxes.empty()) {
    std::printf("no box for \"%s\"\n", o.text.c_str());
  } else {
    std::printf("\"%s\": box %s (%s)\n", o.text.c_str(), boxes[0]["box"].dump().c_str(),
                r.applied ? ("target '" + r.query.target + "', relation " + r.query.relation + " measured on " +
                             std::to_string(r.boxes.size()) + " candidates").c_str()
                          : "similarity of the whole text: no relation applied");
  }
  spdlog::info("ground: {} boxes, relation '{}' {} -> '{}'", boxes.size(), r.query.relation,
               r.applied ? "applied" : "not applied", o.out);
}

void run_ground(const AppState& state, GroundOptions o) {
  if (o.method.empty()) o.method = o.model.empty() ? "relational" : "network";
  if (o.method != "network" && o.method != "similarity" && o.method != "fused" && o.method != "relational") {
    throw Error("ground: --method '" + o.method + "' is not a method; use network, similarity, fused or relational");
  }
  const Json doc = resolve_config(state.opts, {"ground", "ground_prior", "ground_relational"});
  const FreeGroundingConfig config = FreeGroundingConfig::from_json(doc.value("ground", Json::object()), "ground");
  const SimilarityPriorConfig prior_config =
      SimilarityPriorConfig::from_json(doc.value("ground_prior", Json::object()), "ground_prior");
  const RelationalGroundingConfig relational_config =
      RelationalGroundingConfig::from_json(doc.value("ground_relational", Json::object()), "ground_relational");
  if (!o.truth.empty() && o.truth.size() != 6) {
    throw Error("ground: --truth takes 6 numbers x0 y0 z0 x1 y1 z1, got " + std::to_string(o.truth.size()));
  }
  StagedFolder staged("--out", o.out, {{"--map", o.input.map}, {"--decoder", o.input.decoder},
                                       {"--vl-decoder", o.vl_decoder}, {"--model", o.model}});
  const SdfMap map = o.input.load();
  if (map.num_submaps() != 1) {
    throw Error("ground: '" + o.input.map + "' has " + std::to_string(map.num_submaps()) +
                " submaps; grounding reads single-submap maps (higs_infer map)");
  }
  std::optional<GroundingPlotBox> truth;
  if (!o.truth.empty()) truth = GroundingPlotBox{{o.truth[0], o.truth[1], o.truth[2]}, {o.truth[3], o.truth[4], o.truth[5]}};
  if (o.method == "network") return run_ground_network(o, map, truth, staged);
  if (o.method == "fused") return run_ground_fused(o, map, config, prior_config, truth, staged);
  if (o.method == "relational") return run_ground_relational(o, map, config, relational_config, truth, staged);
  const SimilarityRun sim = run_similarity(o, map, config);
  const torch::Tensor& points = sim.surface.points;
  const FreeGroundingResult& r = sim.result;

  Json boxes = Json::array();
  for (const auto& b : r.boxes) boxes.push_back(b.to_json());
  Json result = {{"text", o.text},
                 {"boxes", boxes},
                 {"query_points", points.size(0)},
                 {"map", o.input.map},
                 {"vl_decoder", sim.surface.vl_path},
                 {"config", config.to_json()}};
  result["method"] = "similarity";
  std::vector<GroundingPlotBox> drawn;
  for (const auto& b : r.boxes) drawn.push_back({b.min, b.max});
  write_point_outputs(o, result, points, r.scores, drawn, truth, {{"ground", config.to_json()}}, staged);
  if (r.boxes.empty()) {
    std::printf("no box for \"%s\"\n", o.text.c_str());
  } else {
    const auto& b = r.boxes[0];
    std::printf("\"%s\": box [%.2f %.2f %.2f  %.2f %.2f %.2f] score %.3f (%lld points)\n", o.text.c_str(), b.min.x(),
                b.min.y(), b.min.z(), b.max.x(), b.max.y(), b.max.z(), b.score, static_cast<long long>(b.points));
  }
  spdlog::info("ground: {} boxes from {} surface points -> '{}'", r.boxes.size(), points.size(0), o.out);
}

}  // namespace

void add_ground_command(CLI::App& app, AppState& state) {
  auto o = std::make_shared<GroundOptions>();
  CLI::App* cmd = app.add_subcommand(
      "ground", "Find the object a text names in a map with a VL field; write boxes.json, ground.png");
  cmd->footer(
      "--method network (the default with --model): the SDF-guided grounding network reads the\n"
      "map's fine VL level and its SDF features and ranks its proposals by their confidence at the\n"
      "query's target words (the first words that are not a determiner or a relation); boxes.json\n"
      "holds the best --max-boxes boxes after non-maximum suppression (of the box head's boxes), each\n"
      "the extent of its mask (net.answer_box \"mask\": on the SDF's surface for a network with SDF\n"
      "features) with the head's box beside it (\"head_box\"); ground.png colours the vertices by the\n"
      "best proposal's mask. The query must share words with the model's vocabulary.\n"
      "--method similarity (training-free): the text is embedded by the synthetic world's text side\n"
      "(the stand-in for CLIP's text encoder). The map's surface (mesh vertices at --surface-voxel) is decoded by the VL field,\n"
      "scored by cosine similarity, and points within ground.relative_margin of the best score are\n"
      "grouped into objects by connected cells of ground.cluster_voxel_m (config section \"ground\"),\n"
      "ranked by score mass (sum of score - threshold over their points).\n"
      "--method fused: similarity's boxes, the first ground_prior.prior_boxes (3) of them ordered by\n"
      "the network's most confident proposal whose answer box overlaps them with IoU >=\n"
      "ground_prior.min_iou (0.25), the rest after in similarity's order; when no proposal lands\n"
      "on one, similarity's best box comes first. Each box adds \"similarity_rank\" and, when a\n"
      "proposal landed, \"proposal\", \"confidence\", \"proposal_iou\".\n"
      "--method relational (the default without --model, training-free): the query is read as\n"
      "target, relation and anchors (closest, farthest, next to, on, under, left/right of, between, biggest, smallest and their synonyms);\n"
      "each phrase is grounded by similarity, the anchor is its best box, and the target's boxes (those\n"
      "with ground_relational.min_mass_ratio (0.1) of the best one's mass, none on an anchor) are\n"
      "ordered by the relation measured on the boxes (\"fit\", higher is better). Left/right: the\n"
      "anchor's front is read from the surface around its box (the side its top leans away from, a\n"
      "backrest; else away from a wall right behind it), the side as seen facing it; without a front\n"
      "the candidates nearest the anchor come first. A query without relation words is similarity of\n"
      "the whole text. boxes.json adds \"relation\", \"target\", \"anchors\" (text, box and, for\n"
      "left/right, \"front\") and \"relation_applied\".\n"
      "boxes.json: {\"text\", \"boxes\": [{\"box\": [x0,y0,z0,x1,y1,z1], \"score\", \"mass\", \"points\"}, ...]}, best first.");
  o->input.add_options(cmd, true);
  cmd->add_option("--text", o->text, "Query, e.g. \"the red chair\"")->required();
  cmd->add_option("--out", o->out, "Output folder")->required();
  cmd->add_option("--vl-decoder", o->vl_decoder, "VL decoder weights (default: weights/vl_decoder.pt)");
  cmd->add_option("--method", o->method,
                  "network, similarity, fused or relational (default: network with --model, else relational)");
  cmd->add_option("--model", o->model,
                  "Grounding network weights (--method network or fused; default: weights/grounding.pt)");
  cmd->add_option("--max-boxes", o->max_boxes, "Boxes written by the network, fused and relational paths")
      ->check(kPositive)
      ->capture_default_str();
  cmd->add_option("--surface-voxel", o->surface_voxel_m, "Spacing of the surface query points in metres")
      ->check(kPositive)
      ->capture_default_str();
  cmd->add_option("--truth", o->truth, "Ground-truth box x0 y0 z0 x1 y1 z1 (drawn green; IoU in boxes.json)")
      ->expected(6);
  cmd->callback([&state, o] { state.action = [&state, o] { run_ground(state, *o); }; });
}

}  // namespace higs::cli
