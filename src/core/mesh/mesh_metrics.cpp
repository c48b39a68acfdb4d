#include "core/mesh/mesh_metrics.h"

#include <ATen/Parallel.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cmath>
#include <limits>
#include <vector>

#include "core/base/error.h"
#include "core/mesh/mesh_ops.h"
#include "core/mesh/mesh_sampling.h"
#include "core/base/tensor_check.h"

namespace higs {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();


// Mean and fraction below threshold of `d` over the entries where `mask`
// (optional) is set.
void summarise(const torch::Tensor& d, const torch::Tensor& mask, double threshold, double& mean,
               double& fraction, int64_t& count) {
  const auto sel = mask.defined() ? d.masked_select(mask) : d;
  count = sel.numel();
  if (count == 0) {
    mean = kInf;
    fraction = 0;
    return;
  }
  const auto dd = sel.to(torch::kFloat64);
  mean = dd.mean().item<double>();
  fraction = dd.lt(threshold).to(torch::kFloat64).mean().item<double>();
}

torch::Tensor sample_or_vertices(const TriangleMesh& mesh, const MeshMetricsConfig& c,
                                 int64_t seed, const char* what) {
  check_mesh(mesh, what);
  if (mesh.num_faces() == 0) return mesh.vertices.cpu();
  return sample_surface(mesh, c.num_samples, static_cast<uint64_t>(seed)).points;
}

}  // namespace

void ReconstructionMetrics::write_summary(Json& m) const {
  m["chamfer_l1_m"] = finite_or_null(chamfer_l1_m);
  m["accuracy_m"] = finite_or_null(accuracy_m);
  m["completeness_m"] = finite_or_null(completeness_m);
  m["precision"] = precision;
  m["recall"] = recall;
  m["fscore"] = fscore;
  m["fscore_threshold_m"] = threshold_m;
}

Json ReconstructionMetrics::to_json() const {
  return Json{{"accuracy_m", finite_or_null(accuracy_m)},
              {"completeness_m", finite_or_null(completeness_m)},
              {"chamfer_l1_m", finite_or_null(chamfer_l1_m)},
              {"precision", precision},
              {"recall", recall},
              {"fscore", fscore},
              {"threshold_m", threshold_m},
              {"num_pred_points", num_pred_points},
              {"num_gt_points", num_gt_points},
              {"num_gt_evaluated", num_gt_evaluated}};
}

torch::Tensor nearest_neighbor_distances(const torch::Tensor& queries,
                                         const torch::Tensor& targets) {
  check_tensor(queries, "queries", {-1, 3}, torch::kFloat32);
  check_tensor(targets, "targets", {-1, 3}, torch::kFloat32);
  const int64_t n = queries.size(0), m = targets.size(0);
  // FLANN aborts the process on a non-finite coordinate; refuse it here.
  if (!torch::isfinite(queries).all().item<bool>() || !torch::isfinite(targets).all().item<bool>()) {
    throw Error("nearest_neighbor_distances: the points hold NaN or inf coordinates");
  }
  if (m == 0) return torch::full({n}, kInf, torch::kFloat32);
  const auto t = targets.cpu().contiguous();
  const auto q = queries.cpu().contiguous();
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->resize(static_cast<size_t>(m));
  const float* tp = t.data_ptr<float>();
  for (int64_t i = 0; i < m; ++i) {
    (*cloud)[i] = pcl::PointXYZ(tp[3 * i], tp[3 * i + 1], tp[3 * i + 2]);
  }
  // Exact search (FLANN's default epsilon 0); the built tree is only read
  // by the searches, so they run in parallel.
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(cloud);
  auto out = torch::empty({n}, torch::kFloat32);
  float* op = out.data_ptr<float>();
  const float* qp = q.data_ptr<float>();
  at::parallel_for(0, n, 1024, [&](int64_t b, int64_t e) {
    std::vector<int> idx(1);
    std::vector<float> sq(1);
    for (int64_t i = b; i < e; ++i) {
      const pcl::PointXYZ p(qp[3 * i], qp[3 * i + 1], qp[3 * i + 2]);
      op[i] = tree.nearestKSearch(p, 1, idx, sq) > 0 ? std::sqrt(sq[0])
                                                     : std::numeric_limits<float>::infinity();
    }
  });
  return out;
}

torch::Tensor within_distance(const torch::Tensor& points, const torch::Tensor& reference,
                              double radius_m) {
  TORCH_CHECK(radius_m >= 0, "within_distance: radius_m must be >= 0, got ", radius_m);
  return nearest_neighbor_distances(points, reference).le(radius_m);
}

ReconstructionMetrics compare_point_sets(const torch::Tensor& pred, const torch::Tensor& gt,
                                         double threshold_m, const torch::Tensor& gt_mask) {
  TORCH_CHECK(threshold_m > 0, "compare_point_sets: threshold_m must be > 0, got ", threshold_m);
  if (gt_mask.defined()) check_tensor(gt_mask, "gt_mask", {gt.size(0)}, torch::kBool);
  ReconstructionMetrics r;
  r.threshold_m = threshold_m;
  r.num_pred_points = pred.size(0);
  r.num_gt_points = gt.size(0);
  const auto d_pred = nearest_neighbor_distances(pred, gt);  // accuracy side
  const auto d_gt = nearest_neighbor_distances(gt, pred);    // completeness side
  int64_t unused = 0;
  summarise(d_pred, {}, threshold_m, r.accuracy_m, r.precision, unused);
  summarise(d_gt, gt_mask.defined() ? gt_mask.cpu() : gt_mask, threshold_m, r.completeness_m,
            r.recall, r.num_gt_evaluated);
  r.chamfer_l1_m = 0.5 * (r.accuracy_m + r.completeness_m);
  const double pr = r.precision + r.recall;
  r.fscore = pr > 0 ? 2 * r.precision * r.recall / pr : 0.0;
  return r;
}

MeshMetricsConfig MeshMetricsConfig::from_json(const Json& j, const std::string& path) {
  MeshMetricsConfig c;
  ConfigReader r(j, path);
  r.get("threshold_m", c.threshold_m);
  r.get("num_samples", c.num_samples);
  r.get("seed", c.seed);
  r.get("region_radius_m", c.region_radius_m);
  r.finish();
  c.validate(path);
  return c;
}

Json MeshMetricsConfig::to_json() const {
  return Json{{"threshold_m", threshold_m},
              {"num_samples", num_samples},
              {"seed", seed},
              {"region_radius_m", region_radius_m}};
}

void MeshMetricsConfig::validate(const std::string& path) const {
  const std::string p = path.empty() ? "" : path + ".";
  config_require(std::isfinite(threshold_m) && threshold_m > 0, p + "threshold_m", "must be > 0",
                 threshold_m);
  config_require(num_samples > 0, p + "num_samples", "must be > 0", num_samples);
  config_require(seed >= 0, p + "seed", "must be >= 0", seed);
  config_require(std::isfinite(region_radius_m) && region_radius_m > 0, p + "region_radius_m",
                 "must be > 0", region_radius_m);
}

ReconstructionMetrics evaluate_mesh(const TriangleMesh& pred, const TriangleMesh& gt,
                                    const MeshMetricsConfig& config,
                                    const RegionFunction& region) {
  config.validate("metrics");
  const auto pred_pts = sample_or_vertices(pred, config, config.seed, "evaluate_mesh pred");
  const auto gt_pts = sample_or_vertices(gt, config, config.seed + 1, "evaluate_mesh gt");
  torch::Tensor mask;
  if (region) {
    mask = region(gt_pts);
    TORCH_CHECK(mask.defined() && mask.numel() == gt_pts.size(0),
                "evaluate_mesh: region function must return one flag per gt point");
    mask = mask.reshape({gt_pts.size(0)}).to(torch::kCPU, torch::kBool);
  }
  return compare_point_sets(pred_pts, gt_pts, config.threshold_m, mask);
}

ReconstructionMetrics evaluate_mesh_observed(const TriangleMesh& pred, const TriangleMesh& gt,
                                             const MeshMetricsConfig& config,
                                             const torch::Tensor& observed_points) {
  check_tensor(observed_points, "observed_points", {-1, 3}, torch::kFloat32);
  const double radius = config.region_radius_m;
  const torch::Tensor observed = observed_points.cpu();
  return evaluate_mesh(pred, gt, config, [&](const torch::Tensor& p) {
    return within_distance(p, observed, radius);
  });
}

}  // namespace higs
