// Hierarchical submap alignment (Algorithm 2, Sec. 3.4.2 of the paper).
// Every submap pose is T^w_u = T_hat^w_u Exp(eps_u) (submap 0 is held
// fixed: it defines the world frame), and the corrections eps are found by
// Adam in stages:
//   latent stage, level l = 1..L (Problem feature_alignment, Eq. latent_pgo):
//     sum over overlapping pairs (u, v) of
//       mean_{i in I^{uv}_l} d( f^u_{1:l}(z_i), f^v_{1:l}((T^w_v)^-1 T^w_u z_i) )
//     + sum_u rho(T_hat^w_u, T^w_u),
//     f_{1:l} the concatenated interpolated features of levels 1..l, z_i the
//     level-l vertices of u in the overlap (submap_overlap.h); d the squared
//     L2 distance for SDF grids, 1 - cos for vision-language grids;
//   prediction stage (Eq. pred_pgo): the same with the decoded SDF,
//     (h^u(x_j) - h^v((T^w_v)^-1 T^w_u x_j))^2 over x_j in J^{uv}.
// Each stage starts from the previous stage's poses; its point sets are
// chosen at its start. rho is the trust region of local SLAM
// (slam/tracking/trust_region.h) around the initial poses T_hat.
//
// Two departures from the paper's sums, both so that one set of step sizes
// and one trust-region weight serve every level and every map: each pair's
// cost is the mean over its points (the sum grows with the lattice: a fine
// level has ~125x the vertices of the coarse one), and both directions
// (u, v) and (v, u) of an overlapping pair are used, which makes the cost
// symmetric in the two submaps.
//
// With `levels` empty and only the prediction stage, this is the
// prediction-only alignment (decoded-SDF costs throughout), the stand-in
// for MIPS-Fusion / Vox-Fusion++ that the benchmark compares against.
#pragma once
#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/base/config.h"
#include "models/fields/sdf_map_io.h"
#include "slam/alignment/submap_overlap.h"
#include "slam/tracking/trust_region.h"

namespace higs {

struct SubmapAlignmentConfig {
  // Latent stages, 1-based levels coarse first (Alg. 2 lines 3-5), each with
  // its iteration count k_{f,l} and Adam step size.
  std::vector<int> levels{1, 2};
  std::vector<int> level_iterations{45, 45};
  std::vector<double> level_learning_rates{1e-2, 5e-3};
  std::string final_stage = "sdf";  // "sdf" (Eq. pred_pgo, Alg. 2 line 6) or "none"
  int final_iterations = 10;        // k_s
  double final_learning_rate = 2e-3;
  std::string feature_distance = "l2";  // "l2" (SDF grids) or "cosine" (vision-language grids)
  // Within every stage the step decays exponentially to its learning rate
  // times this at the last iteration (set_decayed_adam_step).
  double final_lr_factor = 1.0;
  // Trust region around the initial poses; the radius should match the
  // expected initial error in the ||(L omega, v)|| metric (5 deg / 0.2 m
  // at L = 1 m is 0.22).
  TrustRegionConfig trust_region{10.0, 0.25, 1.0};
  double overlap_margin_m = 0.0;  // shrink the target box by this when choosing points
  double sdf_band_m = 0.25;       // J^{uv}: finest-level vertices of u with |h^u| < band
  int64_t max_points_per_pair = 5000;  // per pair and stage, a seeded subset (0 = all)
  uint64_t seed = 0;

  static SubmapAlignmentConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error

  int total_iterations() const;
};

struct AlignmentStageRecord {
  std::string name;  // "latent l=1", ..., "sdf"
  int iterations = 0;
  double learning_rate = 0;
  double time_s = 0;
  int pairs = 0;        // pairs with at least one point
  int64_t points = 0;   // summed over pairs
  std::vector<double> cost;       // data cost before each step, then after the last
  std::vector<double> trust_cost; // trust-region term, same indexing
  Json to_json() const;
};

struct SubmapAlignmentResult {
  std::vector<Eigen::Matrix4d> initial;  // T_hat^w_u
  std::vector<Eigen::Matrix4d> aligned;  // T^w_u after the last stage
  std::vector<SubmapPair> pairs;         // overlapping ordered pairs at the start
  std::vector<AlignmentStageRecord> stages;
  double time_s = 0;
  Json to_json() const;
};

// One stage of Algorithm 2: latent at a 0-based level, or the prediction stage.
struct AlignmentStage {
  bool latent = true;
  int level = 0;  // latent stages: 0 = coarse
};

// The optimisation state of one alignment (the corrections eps of submaps
// 1..S-1, Adam per stage). `map` must outlive it; its grids and decoder are
// only read (features are detached, so no gradient reaches them).
class SubmapAlignment {
 public:
  SubmapAlignment(const SdfMap& map, const SubmapAlignmentConfig& config);

  // Chooses the stage's point sets (I^{uv}_l or J^{uv}) at the current poses.
  void begin_stage(const AlignmentStage& stage);
  // The current stage's data cost at corrections eps: [S-1,6] float64 ->
  // scalar float64, differentiable in eps (the trust region not included).
  torch::Tensor cost(const torch::Tensor& eps) const;
  // begin_stage, then `iterations` Adam steps on cost + rho.
  AlignmentStageRecord run_stage(const AlignmentStage& stage, int iterations, double learning_rate,
                                 const std::string& name);

  const torch::Tensor& corrections() const { return eps_; }
  std::vector<Eigen::Matrix4d> poses() const;  // T_hat Exp(eps), submap 0 first

 private:
  struct PairTerms {
    int source = 0, target = 0;
    torch::Tensor z;       // [K,3] float64, source frame
    torch::Tensor values;  // [K,D] source features or [K] source SDF
  };
  torch::Tensor poses_tensor(const torch::Tensor& eps) const;
  torch::Tensor latent(int s, const torch::Tensor& p, int level) const;
  torch::Tensor sdf(int s, const torch::Tensor& p) const;
  torch::Tensor feature_distance(const torch::Tensor& f, const torch::Tensor& g) const;
  const torch::Tensor& vertices(int s, int level);

  const SdfMap& map_;
  SubmapAlignmentConfig c_;
  torch::Tensor T_hat_, eps_;
  std::vector<std::vector<torch::Tensor>> features_;  // detached, per submap and level
  std::vector<std::vector<torch::Tensor>> vertices_;  // cache, per submap and level
  AlignmentStage stage_;
  std::vector<PairTerms> terms_;
};

// Throws higs::Error when the submaps do not share one decoder (naming the
// submaps and the decoders' content hashes) or their grids differ in the
// levels' count or feature widths.
void check_alignable(const SdfMap& map);

// Aligns all submaps of `map` from their stored poses. A map with one
// submap is returned unchanged (no stage runs).
SubmapAlignmentResult align_submaps(const SdfMap& map, const SubmapAlignmentConfig& config);

// The same map with other submap poses (grids, observed grids and decoder shared).
SdfMap with_submap_poses(const SdfMap& map, const std::vector<Eigen::Matrix4d>& T_world_submap);

// Per submap: the correction T_hat^-1 T as rotation (deg) and translation (m).
struct PoseChange {
  double rotation_deg = 0, translation_m = 0;
};
PoseChange pose_change(const Eigen::Matrix4d& from, const Eigen::Matrix4d& to);

}  // namespace higs
