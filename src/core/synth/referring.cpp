// Spatial relations and their evaluation (see synth_referring.h).
#include "core/synth/referring.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "core/base/error.h"

namespace higs::synth {
namespace {

enum class Truth { kFalse, kTrue, kUnclear };

// Three-way test with a dead band: true at or below `yes`, false beyond `no`.
Truth at_most(double value, double yes, double no) {
  if (value <= yes) return Truth::kTrue;
  if (value > no) return Truth::kFalse;
  return Truth::kUnclear;
}

Truth both(Truth a, Truth b) {
  if (a == Truth::kFalse || b == Truth::kFalse) return Truth::kFalse;
  if (a == Truth::kTrue && b == Truth::kTrue) return Truth::kTrue;
  return Truth::kUnclear;
}

Truth either(Truth a, Truth b) {
  if (a == Truth::kTrue || b == Truth::kTrue) return Truth::kTrue;
  if (a == Truth::kFalse && b == Truth::kFalse) return Truth::kFalse;
  return Truth::kUnclear;
}

Eigen::Vector3d center(const SynthObject& o) { return 0.5 * (o.aabb_min + o.aabb_max); }

double volume(const SynthObject& o) { return (o.aabb_max - o.aabb_min).prod(); }

// Euclidean gap between two boxes (0 when they touch or overlap).
double aabb_gap(const SynthObject& a, const SynthObject& b) {
  const Eigen::Vector3d d =
      (a.aabb_min - b.aabb_max).cwiseMax(b.aabb_min - a.aabb_max).cwiseMax(0.0);
  return d.norm();
}

// How far point p lies outside box b's footprint (negative: inside, by the
// distance to the nearest edge).
double outside_footprint(const Eigen::Vector3d& p, const SynthObject& b) {
  const double dx = std::max(b.aabb_min.x() - p.x(), p.x() - b.aabb_max.x());
  const double dy = std::max(b.aabb_min.y() - p.y(), p.y() - b.aabb_max.y());
  return std::max(dx, dy);
}

// t stands on a: the support link, or t's bottom on a's top with t's centre over a.
Truth on_top_of(const SynthObject& t, const SynthObject& a, double tol) {
  if (t.support_id == a.instance_id) return Truth::kTrue;
  const Truth contact = at_most(std::abs(t.aabb_min.z() - a.aabb_max.z()), tol, 2 * tol);
  const Truth over = at_most(outside_footprint(center(t), a), -tol, tol);
  return both(contact, over);
}

// t is under a: a stands on t, or t is below a's top inside a's footprint
// (both reaching down to the same level, e.g. a box on the floor under a table).
Truth below(const SynthObject& t, const SynthObject& a, double tol) {
  const Truth lower_top = at_most(t.aabb_max.z() - a.aabb_max.z(), -2 * tol, -tol);
  const Truth same_base = at_most(t.aabb_min.z() - a.aabb_min.z(), tol, 2 * tol);
  const Truth inside = at_most(outside_footprint(center(t), a), -tol, tol);
  const Truth beneath = both(both(lower_top, same_base), inside);
  return either(on_top_of(a, t, tol), beneath);
}

// Observer in front of the anchor, looking at it: its right is (-sin, cos).
Truth side_of(const SynthObject& t, const SynthObject& a, double sign, const ReferringConfig& c) {
  const Eigen::Vector2d d = (center(t) - center(a)).head<2>();
  const Eigen::Vector2d right(-std::sin(a.yaw_rad), std::cos(a.yaw_rad));
  const double lateral = sign * d.dot(right);
  const Truth offset = at_most(-lateral, -c.side_min_offset_m, -(c.side_min_offset_m - c.side_margin_m));
  const Truth near = at_most(d.norm(), c.side_max_distance_m, c.side_max_distance_m + c.side_margin_m);
  return both(offset, near);
}

Truth between(const SynthObject& t, const SynthObject& a1, const SynthObject& a2,
              const ReferringConfig& c) {
  const Eigen::Vector2d p = center(t).head<2>(), a = center(a1).head<2>(), b = center(a2).head<2>();
  const Eigen::Vector2d ab = b - a;
  const double len = ab.norm();
  if (len < 1e-9) return Truth::kFalse;
  const double along = (p - a).dot(ab) / len;  // metres from a towards b
  const double off = std::abs(ab.x() * (p - a).y() - ab.y() * (p - a).x()) / len;
  const double m = c.between_margin_m;
  const Truth from_a = at_most(-along, -c.between_inset_m, -(c.between_inset_m - m));
  const Truth from_b = at_most(along - len, -c.between_inset_m, -(c.between_inset_m - m));
  const Truth lateral = at_most(off, c.between_max_offset_m, c.between_max_offset_m + m);
  return both(both(from_a, from_b), lateral);
}

const SynthObject* find_object(const IndoorScene& s, int id) {
  for (const auto& o : s.objects) {
    if (o.instance_id == id) return &o;
  }
  return nullptr;
}

}  // namespace

const std::vector<std::string>& referring_relations() {
  static const std::vector<std::string> r = {"closest", "farthest", "next_to", "on",
                                             "under",   "left_of",  "right_of", "between",
                                             "biggest", "smallest"};
  return r;
}

std::vector<int> objects_named(const IndoorScene& scene, const NounPhrase& name) {
  std::vector<int> ids;
  for (const auto& o : scene.objects) {
    if (o.category == name.category && (name.color.empty() || o.color == name.color)) {
      ids.push_back(o.instance_id);
    }
  }
  return ids;
}

Resolution resolve(const IndoorScene& scene, const ReferringQuery& q, const ReferringConfig& c) {
  Resolution res;
  const auto& rels = referring_relations();
  if (std::find(rels.begin(), rels.end(), q.relation) == rels.end()) {
    throw Error("referring expression: unknown relation '" + q.relation + "'");
  }
  const bool superlative = q.relation == "biggest" || q.relation == "smallest";
  const size_t arity = superlative ? 0 : (q.relation == "between" ? 2 : 1);
  if (q.anchors.size() != arity) {
    throw Error("referring expression: relation '" + q.relation + "' takes " +
                std::to_string(arity) + " anchor(s), got " + std::to_string(q.anchors.size()));
  }
  std::vector<const SynthObject*> anchors;
  for (const auto& name : q.anchors) {
    const auto ids = objects_named(scene, name);
    if (ids.size() != 1) return res;
    res.anchor_ids.push_back(ids[0]);
    anchors.push_back(find_object(scene, ids[0]));
  }
  if (arity == 2 && res.anchor_ids[0] == res.anchor_ids[1]) return res;
  if ((q.relation == "left_of" || q.relation == "right_of") &&
      std::find(c.oriented_categories.begin(), c.oriented_categories.end(),
                anchors[0]->category) == c.oriented_categories.end()) {
    return res;  // no front, so no left or right
  }
  res.anchors_unique = true;

  std::vector<const SynthObject*> cands;
  for (int id : objects_named(scene, q.target)) {
    if (std::find(res.anchor_ids.begin(), res.anchor_ids.end(), id) == res.anchor_ids.end()) {
      cands.push_back(find_object(scene, id));
    }
  }
  res.candidates = static_cast<int>(cands.size());
  for (int id : objects_named(scene, {q.target.category, ""})) {
    if (std::find(res.anchor_ids.begin(), res.anchor_ids.end(), id) == res.anchor_ids.end()) {
      ++res.same_category;
    }
  }
  if (cands.empty()) return res;

  const bool extreme = superlative || q.relation == "closest" || q.relation == "farthest";
  if (extreme) {
    // Score to maximise; the winner must beat every other candidate by a margin.
    std::vector<double> score;
    for (const auto* t : cands) {
      if (q.relation == "closest") score.push_back(-(center(*t) - center(*anchors[0])).norm());
      if (q.relation == "farthest") score.push_back((center(*t) - center(*anchors[0])).norm());
      if (q.relation == "biggest") score.push_back(std::log(std::max(volume(*t), 1e-12)));
      if (q.relation == "smallest") score.push_back(-std::log(std::max(volume(*t), 1e-12)));
    }
    const double margin = superlative ? std::log1p(c.size_margin_ratio) : c.extreme_margin_m;
    const size_t best = std::max_element(score.begin(), score.end()) - score.begin();
    res.matches.push_back(cands[best]->instance_id);
    for (size_t i = 0; i < cands.size(); ++i) {
      if (i != best && score[i] > score[best] - margin) res.unclear.push_back(cands[i]->instance_id);
    }
    return res;
  }

  for (const auto* t : cands) {
    Truth truth = Truth::kFalse;
    const SynthObject& a = *anchors[0];
    if (q.relation == "next_to") {
      truth = at_most(aabb_gap(*t, a), c.next_to_max_gap_m, c.next_to_max_gap_m + c.next_to_margin_m);
    } else if (q.relation == "on") {
      truth = on_top_of(*t, a, c.contact_tol_m);
    } else if (q.relation == "under") {
      truth = below(*t, a, c.contact_tol_m);
    } else if (q.relation == "left_of") {
      truth = side_of(*t, a, -1.0, c);
    } else if (q.relation == "right_of") {
      truth = side_of(*t, a, 1.0, c);
    } else if (q.relation == "between") {
      truth = between(*t, a, *anchors[1], c);
    }
    if (truth == Truth::kTrue) res.matches.push_back(t->instance_id);
    if (truth == Truth::kUnclear) res.unclear.push_back(t->instance_id);
  }
  return res;
}

}  // namespace higs::synth
