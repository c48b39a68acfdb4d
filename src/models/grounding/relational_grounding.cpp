// Relations measured on similarity's boxes (relational_grounding.h).
#include "models/grounding/relational_grounding.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/base/error.h"
#include "core/base/tensor_check.h"
#include "models/grounding/anchor_front.h"

namespace higs {
namespace {

// Left / right: a centre this far to the side counts as beside the anchor.
constexpr double kBesideM = 0.3;

Eigen::Vector3d centre(const BoxExtent& b) { return 0.5 * (b.min + b.max); }

// Gap between two boxes: the length of the shortest segment joining them.
double box_gap(const BoxExtent& a, const BoxExtent& b) {
  const Eigen::Vector3d d = (a.min - b.max).cwiseMax(b.min - a.max).cwiseMax(0.0);
  return d.norm();
}

// How far a point's xy lies outside a box's footprint (0 inside).
double outside_footprint(const Eigen::Vector3d& p, const BoxExtent& b) {
  const Eigen::Vector2d d = (b.min.head<2>() - p.head<2>()).cwiseMax(p.head<2>() - b.max.head<2>()).cwiseMax(0.0);
  return d.norm();
}

double log_volume(const BoxExtent& b) {
  const Eigen::Vector3d e = (b.max - b.min).cwiseMax(1e-3);  // a flat box still has a size
  return std::log(e.prod());
}

size_t anchors_taken(const std::string& relation) {
  if (relation == "biggest" || relation == "smallest") return 0;
  return relation == "between" ? 2 : 1;
}

BoxExtent extent(const GroundedBox& b) { return {b.min, b.max, Eigen::Vector2d::Zero()}; }

// Similarity of every point to a phrase.
torch::Tensor phrase_scores(const torch::Tensor& unit_features, const TextEmbedder& embed, const std::string& phrase) {
  const torch::Tensor t = embed(phrase).to(torch::kFloat32);
  if (t.dim() != 1 || t.size(0) != unit_features.size(1)) {
    throw Error("relational grounding: the embedding of '" + phrase + "' has " + std::to_string(t.numel()) +
                " numbers, the features " + std::to_string(unit_features.size(1)));
  }
  return unit_features.matmul(t / t.norm().clamp_min(1e-8)).contiguous();  // as ground_free
}

}  // namespace

RelationalGroundingConfig RelationalGroundingConfig::from_json(const Json& j, const std::string& path) {
  RelationalGroundingConfig c;
  ConfigReader r(j, path);
  r.get("min_mass_ratio", c.min_mass_ratio);
  r.get("anchor_iou", c.anchor_iou);
  r.get("between_inset_m", c.between_inset_m);
  r.get("orient_anchors", c.orient_anchors);
  r.finish();
  c.validate(path);
  return c;
}

Json RelationalGroundingConfig::to_json() const {
  return {{"min_mass_ratio", min_mass_ratio},
          {"anchor_iou", anchor_iou},
          {"between_inset_m", between_inset_m},
          {"orient_anchors", orient_anchors}};
}

void RelationalGroundingConfig::validate(const std::string& path) const {
  config_require(min_mass_ratio >= 0 && min_mass_ratio <= 1, config_key_path(path, "min_mass_ratio"),
                 "must be in [0, 1]", min_mass_ratio);
  config_require(anchor_iou > 0 && anchor_iou <= 1, config_key_path(path, "anchor_iou"), "must be in (0, 1]",
                 anchor_iou);
  config_require(between_inset_m >= 0, config_key_path(path, "between_inset_m"), "must be >= 0", between_inset_m);
}

bool is_side_relation(const std::string& relation) { return relation == "left_of" || relation == "right_of"; }

double relation_fit(const std::string& relation, const BoxExtent& t, const std::vector<BoxExtent>& anchors,
                    const RelationalGroundingConfig& config) {
  const auto& known = spatial_relations();
  if (std::find(known.begin(), known.end(), relation) == known.end()) {
    throw Error("relation_fit: unknown relation '" + relation + "'");
  }
  if (anchors.size() != anchors_taken(relation)) {
    throw Error("relation_fit: '" + relation + "' takes " + std::to_string(anchors_taken(relation)) +
                " anchor(s), got " + std::to_string(anchors.size()));
  }
  if (relation == "biggest") return log_volume(t);
  if (relation == "smallest") return -log_volume(t);
  const BoxExtent& a = anchors[0];
  const double distance = (centre(t) - centre(a)).norm();
  if (is_side_relation(relation)) {
    if (a.front.squaredNorm() == 0) return -distance;
    const Eigen::Vector2d f = a.front.normalized();
    const Eigen::Vector2d right(-f.y(), f.x());
    const double lateral = (relation == "right_of" ? 1.0 : -1.0) * (centre(t) - centre(a)).head<2>().dot(right);
    return std::min(lateral, kBesideM) - 0.1 * distance;
  }
  if (relation == "closest") return -distance;
  if (relation == "farthest") return distance;
  if (relation == "next_to") return -box_gap(t, a);
  if (relation == "on") return -(std::abs(t.min.z() - a.max.z()) + outside_footprint(centre(t), a));
  if (relation == "under") return -(std::max(0.0, t.max.z() - a.max.z()) + outside_footprint(centre(t), a));
  // between: the segment joining the anchors' centres, in xy.
  const Eigen::Vector2d p = centre(t).head<2>(), s = centre(a).head<2>(), e = centre(anchors[1]).head<2>();
  const Eigen::Vector2d se = e - s;
  const double len = se.norm();
  if (len < 1e-9) return -(p - s).norm();
  const double along = (p - s).dot(se) / len;
  const double off = std::abs(se.x() * (p - s).y() - se.y() * (p - s).x()) / len;
  const double inset = std::min(config.between_inset_m, 0.5 * len);
  return -(off + std::max(0.0, inset - along) + std::max(0.0, along - (len - inset)));
}

RelationalGroundingResult ground_relational(const torch::Tensor& points, const torch::Tensor& unit_features,
                                            const std::string& text, const TextEmbedder& embed,
                                            const FreeGroundingConfig& grouping,
                                            const RelationalGroundingConfig& config) {
  config.validate("relational grounding");
  check_tensor(points, "points", {-1, 3}, torch::kFloat32);
  check_tensor(unit_features, "features", {points.size(0), -1}, torch::kFloat32);
  RelationalGroundingResult out;
  out.query = parse_spatial_query(text);
  const auto whole_text = [&]() {
    FreeGroundingResult g = ground_scored(points, phrase_scores(unit_features, embed, text), grouping);
    out.boxes = std::move(g.boxes);
    out.scores = std::move(g.scores);
    out.fit.clear();
    out.applied = false;
    return std::move(out);
  };
  if (out.query.relation.empty()) return whole_text();

  std::vector<BoxExtent> anchors;
  for (const std::string& phrase : out.query.anchors) {
    const FreeGroundingResult a = ground_scored(points, phrase_scores(unit_features, embed, phrase), grouping);
    if (a.boxes.empty()) return whole_text();
    out.anchors.push_back(a.boxes[0]);
    anchors.push_back(extent(a.boxes[0]));
  }
  if (config.orient_anchors && is_side_relation(out.query.relation)) {
    anchors[0].front = anchor_front(points, anchors[0]);
    out.anchor_front = anchors[0].front;
  }
  FreeGroundingResult target = ground_scored(points, phrase_scores(unit_features, embed, out.query.target), grouping);
  std::vector<GroundedBox> candidates;
  for (const GroundedBox& b : target.boxes) {
    if (b.mass < config.min_mass_ratio * target.boxes.front().mass) continue;
    bool is_anchor = false;
    for (const BoxExtent& a : anchors) is_anchor = is_anchor || box_iou(b.min, b.max, a.min, a.max) >= config.anchor_iou;
    if (!is_anchor) candidates.push_back(b);
  }
  if (candidates.empty()) return whole_text();
  std::vector<double> fit;
  for (const GroundedBox& b : candidates) fit.push_back(relation_fit(out.query.relation, extent(b), anchors, config));
  std::vector<size_t> order(candidates.size());
  std::iota(order.begin(), order.end(), size_t(0));
  std::stable_sort(order.begin(), order.end(), [&](size_t i, size_t j) { return fit[i] > fit[j]; });
  for (size_t i : order) {
    out.boxes.push_back(candidates[i]);
    out.fit.push_back(fit[i]);
  }
  out.scores = std::move(target.scores);
  out.applied = true;
  return out;
}

}  // namespace higs
