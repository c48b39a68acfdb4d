// Reconstruction metrics between point sets and meshes, as used by the
// neural-SLAM literature (e.g. NICE-SLAM, iSDF evaluations): accuracy =
// mean distance from predicted points to the ground truth, completeness =
// mean distance from ground-truth points to the prediction, Chamfer-L1 =
// their mean (all in metres); precision / recall / F-score at a distance
// threshold (Knapitsch et al. 2017, Tanks and Temples).
#pragma once
#include <torch/types.h>

#include <functional>
#include <string>

#include "core/base/config.h"
#include "core/mesh/mesh.h"

namespace higs {

struct ReconstructionMetrics {
  double accuracy_m = 0;      // mean pred -> gt distance (inf when a set is empty)
  double completeness_m = 0;  // mean gt -> pred distance over the evaluated gt points
  double chamfer_l1_m = 0;    // (accuracy + completeness) / 2
  double precision = 0;       // fraction of pred points closer than threshold to gt
  double recall = 0;          // fraction of evaluated gt points closer than threshold to pred
  double fscore = 0;          // 2 P R / (P + R), 0 when both are 0
  double threshold_m = 0.05;
  int64_t num_pred_points = 0;
  int64_t num_gt_points = 0;
  int64_t num_gt_evaluated = 0;  // gt points inside the completeness region

  Json to_json() const;  // non-finite distances become null
  // The summary keys of mapping outputs, written flat into `m`:
  // chamfer_l1_m, accuracy_m, completeness_m, precision, recall, fscore,
  // fscore_threshold_m.
  void write_summary(Json& m) const;
};

// Distance from every query to its nearest target (exact KD-tree search).
// queries: [N,3] float32, targets: [M,3] float32 (same frame) -> [N] float32;
// +inf everywhere when M = 0.
torch::Tensor nearest_neighbor_distances(const torch::Tensor& queries,
                                         const torch::Tensor& targets);

// Points within `radius_m` of any reference point: points [N,3], reference
// [M,3] float32 -> [N] bool.
torch::Tensor within_distance(const torch::Tensor& points, const torch::Tensor& reference,
                              double radius_m);

// Metrics between two point sets: pred [N,3], gt [M,3] float32. gt_mask
// ([M] bool, optional) restricts completeness and recall to part of the
// ground truth (e.g. the observed region of a partial scan); accuracy and
// precision always use every predicted point.
ReconstructionMetrics compare_point_sets(const torch::Tensor& pred, const torch::Tensor& gt,
                                         double threshold_m = 0.05,
                                         const torch::Tensor& gt_mask = {});

struct MeshMetricsConfig {
  double threshold_m = 0.05;       // precision / recall distance
  int64_t num_samples = 200000;    // surface samples per mesh
  int64_t seed = 0;                // sampling seed (gt uses seed + 1)
  double region_radius_m = 0.1;    // gt points within this of observed points count

  static MeshMetricsConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;
};

// points: [K,3] float32 -> [K] bool, true where ground truth is evaluated.
using RegionFunction = std::function<torch::Tensor(const torch::Tensor& points)>;

// Samples both meshes uniformly by area (a mesh without faces is used as its
// vertex set) and compares the samples. `region` (optional) selects the gt
// points that count for completeness and recall.
ReconstructionMetrics evaluate_mesh(const TriangleMesh& pred, const TriangleMesh& gt,
                                    const MeshMetricsConfig& config,
                                    const RegionFunction& region = {});

// As above, with the region = gt points within config.region_radius_m of
// `observed_points` ([K,3] float32, e.g. back-projected depth).
ReconstructionMetrics evaluate_mesh_observed(const TriangleMesh& pred, const TriangleMesh& gt,
                                             const MeshMetricsConfig& config,
                                             const torch::Tensor& observed_points);

}  // namespace higs
