// Trajectory accuracy: Umeyama alignment, absolute trajectory error (ATE /
// APE) and relative pose error (RPE), with the definitions of the TUM RGB-D
// benchmark (Sturm et al., IROS 2012, Sec. VI) and the pair selection of the
// evo package (Grupp, github.com/MichaelGrupp/evo), so numbers compare 1:1.
// Poses are T_world_sensor; trajectories must already be associated (pose k
// of the reference pairs with pose k of the estimate, see trajectory.h).
#pragma once
#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

namespace higs {

// Summary of a list of errors (std is the population standard deviation).
struct ErrorStats {
  size_t count = 0;
  double rmse = 0, mean = 0, median = 0, std = 0, min = 0, max = 0, sse = 0;
  nlohmann::json to_json() const;
};
ErrorStats compute_error_stats(const std::vector<double>& errors);

// dst ~ scale * R * src + t, least squares over corresponding columns.
struct Similarity3 {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  double scale = 1.0;
  // Applies the transform to a pose: [s R R_p, s R t_p + t].
  Eigen::Matrix4d apply(const Eigen::Matrix4d& T) const;
};

// Umeyama, "Least-squares estimation of transformation parameters between two
// point patterns", IEEE TPAMI 13(4), 1991 (eqs. 38-42). src, dst: 3xN, N >= 3
// (N >= 2 with_scale = false works when the points are not collinear).
// Throws higs::Error for degenerate input (mismatched sizes, zero variance).
Similarity3 umeyama_alignment(const Eigen::Matrix3Xd& src, const Eigen::Matrix3Xd& dst,
                              bool with_scale);

enum class AlignMode { kNone, kSe3, kSim3 };
// "none", "se3", "sim3" (throws higs::Error naming `what` otherwise).
AlignMode parse_align_mode(const std::string& s, const std::string& what);
std::string to_string(AlignMode mode);

struct AteResult {
  Similarity3 alignment;               // applied to the estimate
  ErrorStats translation_m;            // |t_ref - t_est_aligned|
  ErrorStats rotation_deg;             // angle of R_est_aligned^T R_ref
  std::vector<double> translation_errors_m;
  std::vector<double> rotation_errors_deg;
  nlohmann::json to_json() const;
};
// ATE after aligning the estimate's positions to the reference's.
AteResult compute_ate(const std::vector<Eigen::Matrix4d>& T_world_ref,
                      const std::vector<Eigen::Matrix4d>& T_world_est, AlignMode align);

struct RpeConfig {
  double delta = 1.0;
  std::string delta_unit = "frames";  // "frames" or "m" (travelled path length)
  bool all_pairs = false;             // every start index instead of consecutive pairs
  bool pairs_from_reference = false;  // select pairs on the reference path (else estimate)
  double rel_tol = 0.1;               // all_pairs with "m": accept |path - delta| <= rel_tol*delta

  static RpeConfig from_json(const nlohmann::json& j, const std::string& path);
  nlohmann::json to_json() const;
  void validate(const std::string& path) const;
};

// Index pairs (i, j), i < j, chosen on `poses` as evo does:
//   frames, consecutive: 0, d, 2d, ...; all: (i, i + d);
//   m, consecutive: the first index where the path travelled since the last
//     chosen index reaches delta, repeatedly, paired neighbour to neighbour;
//   m, all: for each i, the j whose path length from i is closest to delta,
//     kept when within rel_tol * delta.
std::vector<std::pair<size_t, size_t>> rpe_pairs(const std::vector<Eigen::Matrix4d>& poses,
                                                 const RpeConfig& config);

struct RpeResult {
  std::vector<std::pair<size_t, size_t>> pairs;
  ErrorStats translation_m;   // |trans(E)|, E = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j)
  ErrorStats rotation_deg;    // angle of rot(E)
  std::vector<double> translation_errors_m;
  std::vector<double> rotation_errors_deg;
  nlohmann::json to_json() const;
};
// Q = reference, P = estimate (no alignment: RPE is invariant to a rigid one).
RpeResult compute_rpe(const std::vector<Eigen::Matrix4d>& T_world_ref,
                      const std::vector<Eigen::Matrix4d>& T_world_est, const RpeConfig& config);

// Rotation angle of R in degrees, in [0, 180].
double rotation_angle_deg(const Eigen::Matrix3d& R);

}  // namespace higs
