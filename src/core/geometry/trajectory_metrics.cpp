#include "core/geometry/trajectory_metrics.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include "core/base/config.h"
#include "core/base/error.h"

namespace higs {
namespace {

void check_same_size(const std::vector<Eigen::Matrix4d>& a, const std::vector<Eigen::Matrix4d>& b,
                     const char* what) {
  if (a.size() != b.size()) {
    throw Error(std::string(what) + ": reference has " + std::to_string(a.size()) +
                " poses, estimate " + std::to_string(b.size()) + " (associate them first)");
  }
  if (a.empty()) throw Error(std::string(what) + ": empty trajectories");
}

Eigen::Matrix4d relative(const Eigen::Matrix4d& A, const Eigen::Matrix4d& B) {
  // A^-1 B for rigid A, via the transpose of its rotation.
  Eigen::Matrix4d Ainv = Eigen::Matrix4d::Identity();
  Ainv.topLeftCorner<3, 3>() = A.topLeftCorner<3, 3>().transpose();
  Ainv.topRightCorner<3, 1>() = -Ainv.topLeftCorner<3, 3>() * A.topRightCorner<3, 1>();
  return Ainv * B;
}

nlohmann::json matrix_json(const Eigen::Matrix3d& R) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) rows.push_back({R(r, 0), R(r, 1), R(r, 2)});
  return rows;
}

}  // namespace

nlohmann::json ErrorStats::to_json() const {
  return {{"count", count}, {"rmse", rmse}, {"mean", mean}, {"median", median}, {"std", std},
          {"min", min},     {"max", max},   {"sse", sse}};
}

ErrorStats compute_error_stats(const std::vector<double>& errors) {
  ErrorStats s;
  s.count = errors.size();
  if (errors.empty()) return s;
  double sum = 0;
  for (double e : errors) {
    sum += e;
    s.sse += e * e;
  }
  const double n = static_cast<double>(errors.size());
  s.mean = sum / n;
  s.rmse = std::sqrt(s.sse / n);
  double var = 0;
  for (double e : errors) var += (e - s.mean) * (e - s.mean);
  s.std = std::sqrt(var / n);
  std::vector<double> sorted = errors;
  std::sort(sorted.begin(), sorted.end());
  s.min = sorted.front();
  s.max = sorted.back();
  const size_t m = sorted.size() / 2;
  s.median = sorted.size() % 2 ? sorted[m] : 0.5 * (sorted[m - 1] + sorted[m]);
  return s;
}

Eigen::Matrix4d Similarity3::apply(const Eigen::Matrix4d& T) const {
  Eigen::Matrix4d out = Eigen::Matrix4d::Identity();
  out.topLeftCorner<3, 3>() = R * T.topLeftCorner<3, 3>();
  out.topRightCorner<3, 1>() = scale * (R * T.topRightCorner<3, 1>()) + t;
  return out;
}

Similarity3 umeyama_alignment(const Eigen::Matrix3Xd& src, const Eigen::Matrix3Xd& dst,
                              bool with_scale) {
  if (src.cols() != dst.cols() || src.cols() < 2) {
    throw Error("umeyama_alignment: need the same number (>= 2) of points, got " +
                std::to_string(src.cols()) + " and " + std::to_string(dst.cols()));
  }
  // Zero variance would make Eigen's scale a division by zero: say so instead.
  const Eigen::Matrix3Xd centred = src.colwise() - Eigen::Vector3d(src.rowwise().mean());
  if (!(centred.squaredNorm() > 0)) throw Error("umeyama_alignment: source points have zero variance");
  // Umeyama (PAMI 1991), eqs. (34)-(42), with the reflection fix of eqs. (39)-(40).
  const Eigen::Matrix4d T = Eigen::umeyama(src, dst, with_scale);
  Similarity3 out;
  out.scale = with_scale ? std::cbrt(T.topLeftCorner<3, 3>().determinant()) : 1.0;
  out.R = T.topLeftCorner<3, 3>() / out.scale;
  out.t = T.topRightCorner<3, 1>();
  return out;
}

AlignMode parse_align_mode(const std::string& s, const std::string& what) {
  if (s == "none") return AlignMode::kNone;
  if (s == "se3") return AlignMode::kSe3;
  if (s == "sim3") return AlignMode::kSim3;
  throw Error(what + ": alignment must be 'none', 'se3' or 'sim3', got '" + s + "'");
}

std::string to_string(AlignMode mode) {
  switch (mode) {
    case AlignMode::kNone: return "none";
    case AlignMode::kSe3: return "se3";
    case AlignMode::kSim3: return "sim3";
  }
  return "none";
}

double rotation_angle_deg(const Eigen::Matrix3d& R) {
  // atan2(|skew|, cos) keeps full precision near 0 and near 180 degrees.
  const Eigen::Vector3d v(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  const double c = std::clamp(0.5 * (R.trace() - 1.0), -1.0, 1.0);
  return std::atan2(0.5 * v.norm(), c) * 180.0 / M_PI;
}

nlohmann::json AteResult::to_json() const {
  return {{"translation_m", translation_m.to_json()},
          {"rotation_deg", rotation_deg.to_json()},
          {"alignment",
           {{"R", matrix_json(alignment.R)},
            {"t", {alignment.t.x(), alignment.t.y(), alignment.t.z()}},
            {"scale", alignment.scale}}}};
}

AteResult compute_ate(const std::vector<Eigen::Matrix4d>& T_world_ref,
                      const std::vector<Eigen::Matrix4d>& T_world_est, AlignMode align) {
  check_same_size(T_world_ref, T_world_est, "compute_ate");
  const size_t n = T_world_ref.size();
  AteResult res;
  if (align != AlignMode::kNone) {
    Eigen::Matrix3Xd src(3, n), dst(3, n);
    for (size_t i = 0; i < n; ++i) {
      src.col(i) = T_world_est[i].topRightCorner<3, 1>();
      dst.col(i) = T_world_ref[i].topRightCorner<3, 1>();
    }
    res.alignment = umeyama_alignment(src, dst, align == AlignMode::kSim3);
  }
  res.translation_errors_m.resize(n);
  res.rotation_errors_deg.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Matrix4d est = res.alignment.apply(T_world_est[i]);
    res.translation_errors_m[i] =
        (T_world_ref[i].topRightCorner<3, 1>() - est.topRightCorner<3, 1>()).norm();
    res.rotation_errors_deg[i] = rotation_angle_deg(
        est.topLeftCorner<3, 3>().transpose() * T_world_ref[i].topLeftCorner<3, 3>());
  }
  res.translation_m = compute_error_stats(res.translation_errors_m);
  res.rotation_deg = compute_error_stats(res.rotation_errors_deg);
  return res;
}

RpeConfig RpeConfig::from_json(const nlohmann::json& j, const std::string& path) {
  RpeConfig c;
  ConfigReader r(j, path);
  r.get("delta", c.delta);
  r.get("delta_unit", c.delta_unit);
  r.get("all_pairs", c.all_pairs);
  r.get("pairs_from_reference", c.pairs_from_reference);
  r.get("rel_tol", c.rel_tol);
  r.finish();
  c.validate(path);
  return c;
}

nlohmann::json RpeConfig::to_json() const {
  return {{"delta", delta},
          {"delta_unit", delta_unit},
          {"all_pairs", all_pairs},
          {"pairs_from_reference", pairs_from_reference},
          {"rel_tol", rel_tol}};
}

void RpeConfig::validate(const std::string& path) const {
  auto key = [&](const char* k) { return path.empty() ? std::string(k) : path + "." + k; };
  config_require(delta_unit == "frames" || delta_unit == "m", key("delta_unit"),
                 "must be 'frames' or 'm'", delta_unit);
  config_require(std::isfinite(delta) && delta > 0, key("delta"), "must be positive", delta);
  config_require(delta_unit != "frames" || delta == std::floor(delta), key("delta"),
                 "must be a whole number of frames", delta);
  config_require(std::isfinite(rel_tol) && rel_tol >= 0, key("rel_tol"), "must be >= 0", rel_tol);
}

std::vector<std::pair<size_t, size_t>> rpe_pairs(const std::vector<Eigen::Matrix4d>& poses,
                                                 const RpeConfig& config) {
  config.validate("rpe");
  const size_t n = poses.size();
  std::vector<std::pair<size_t, size_t>> pairs;
  std::vector<size_t> ids;
  if (config.delta_unit == "frames") {
    const auto d = static_cast<size_t>(config.delta);
    if (config.all_pairs) {
      for (size_t i = 0; i + d < n; ++i) pairs.emplace_back(i, i + d);
      return pairs;
    }
    for (size_t i = 0; i < n; i += d) ids.push_back(i);
  } else if (config.all_pairs) {
    // Path length from the start, then for each i the j > i whose path from i
    // is closest to delta (ties to the earlier j).
    std::vector<double> path(n, 0.0);
    for (size_t k = 1; k < n; ++k) {
      path[k] = path[k - 1] +
                (poses[k].topRightCorner<3, 1>() - poses[k - 1].topRightCorner<3, 1>()).norm();
    }
    const double tol = config.delta * config.rel_tol;
    for (size_t i = 0; i + 1 < n; ++i) {
      const double target = path[i] + config.delta;
      size_t j = static_cast<size_t>(
          std::lower_bound(path.begin() + i + 1, path.end(), target) - path.begin());
      if (j == n || (j > i + 1 && target - path[j - 1] <= path[j] - target)) --j;
      if (std::abs(path[j] - target) <= tol) pairs.emplace_back(i, j);
    }
    return pairs;
  } else {
    // Consecutive: an index is chosen each time the path travelled since the
    // previous choice reaches delta (evo's filter_pairs_by_path; the first
    // chosen index is the first such point, not index 0).
    double travelled = 0.0;
    for (size_t k = 0; k < n; ++k) {
      if (k > 0) {
        travelled +=
            (poses[k].topRightCorner<3, 1>() - poses[k - 1].topRightCorner<3, 1>()).norm();
      }
      if (travelled >= config.delta) {
        ids.push_back(k);
        travelled = 0.0;
      }
    }
  }
  for (size_t k = 0; k + 1 < ids.size(); ++k) pairs.emplace_back(ids[k], ids[k + 1]);
  return pairs;
}

nlohmann::json RpeResult::to_json() const {
  return {{"pairs", pairs.size()},
          {"translation_m", translation_m.to_json()},
          {"rotation_deg", rotation_deg.to_json()}};
}

RpeResult compute_rpe(const std::vector<Eigen::Matrix4d>& T_world_ref,
                      const std::vector<Eigen::Matrix4d>& T_world_est, const RpeConfig& config) {
  check_same_size(T_world_ref, T_world_est, "compute_rpe");
  RpeResult res;
  res.pairs = rpe_pairs(config.pairs_from_reference ? T_world_ref : T_world_est, config);
  if (res.pairs.empty()) {
    throw Error("compute_rpe: delta = " + std::to_string(config.delta) + " " + config.delta_unit +
                " gives no pose pairs on " + std::to_string(T_world_ref.size()) + " poses");
  }
  for (const auto& [i, j] : res.pairs) {
    // TUM RGB-D benchmark, eq. (3): E = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j).
    const Eigen::Matrix4d E =
        relative(relative(T_world_ref[i], T_world_ref[j]), relative(T_world_est[i], T_world_est[j]));
    res.translation_errors_m.push_back(E.topRightCorner<3, 1>().norm());
    res.rotation_errors_deg.push_back(rotation_angle_deg(E.topLeftCorner<3, 3>()));
  }
  res.translation_m = compute_error_stats(res.translation_errors_m);
  res.rotation_deg = compute_error_stats(res.rotation_errors_deg);
  return res;
}

}  // namespace higs
