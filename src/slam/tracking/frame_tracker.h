// Tracking one frame against a frozen SDF field (Sec. 3.4.1 of the paper, Eq.
// local_slam with the features fixed): the frame's pose is T = T_hat Exp(eps)
// and only eps is optimised, with Adam, on the SDF cost of the frame's
// samples (slam/sdf/sdf_loss.h) moved into the world by T, plus the trust
// region term (trust_region.h) that keeps T near the odometry guess T_hat.
//
// Samples are drawn once per frame in the sensor frame: along each chosen ray
// the measured surface point and near-surface points (sdf_sampling.h); with
// sampling.stratified_samples > 0 also free-space samples, whose ray bounds
// enter the cost as Eq. 5-7 say. A surface sample of a correct pose lies on
// the zero level set, so the cost pulls the frame onto the mapped surface.
// The iterations end early once an Adam step moves the pose by less than
// convergence_m (in the trust region's metric, ||(L omega, v)||).
#pragma once
#include <torch/types.h>

#include <Eigen/Core>
#include <functional>

#include "core/base/config.h"
#include "core/sensor/frame.h"
#include "slam/sdf/sdf_loss.h"
#include "slam/sdf/sdf_sampling.h"
#include "slam/tracking/trust_region.h"

namespace higs {

struct TrackingConfig {
  int iterations = 40;           // at most, per frame
  int min_iterations = 5;        // before the convergence test may stop
  double learning_rate = 1e-3;   // Adam on eps (radians and metres)
  // The step decays exponentially to learning_rate * final_lr_factor over
  // the iterations: Adam's steps keep their size whatever the gradient, so
  // without decay the pose keeps jittering by ~learning_rate at the end.
  double final_lr_factor = 0.05;
  double convergence_m = 1e-4;   // pose step below which tracking stops
  SdfSamplingConfig sampling = default_sampling();
  SdfLossConfig loss;
  TrustRegionConfig trust_region;

  static SdfSamplingConfig default_sampling();  // 600 rays, 4 surface samples, no free space
  static TrackingConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

// One frame's supervision samples in its own sensor frame.
struct FrameSamples {
  torch::Tensor points_sensor;  // [M,3] float32
  torch::Tensor bound;          // [M] float32, ray bounds (sdf_sampling.h)
  torch::Tensor kind;           // [M] int8, SdfSampleKind
};

// Draws sampling.rays_per_frame rays of `frame` (its pose is ignored).
// Throws higs::Error naming the frame when it has no valid depth.
FrameSamples sample_frame(const Frame& frame, const SdfSamplingConfig& sampling, uint64_t seed);

// points: [M,3] float32 world -> SDF [M], differentiable in the points.
using WorldSdf = std::function<torch::Tensor(const torch::Tensor& points_world)>;

struct TrackingResult {
  Eigen::Matrix4d T_world_sensor = Eigen::Matrix4d::Identity();
  Eigen::Matrix<double, 6, 1> eps = Eigen::Matrix<double, 6, 1>::Zero();  // final correction
  int iterations = 0;
  bool converged = false;
  double initial_cost = 0, final_cost = 0;  // SDF cost (no trust region) before and after
};

// Minimises over eps the cost of `samples` under T_hat Exp(eps). `sdf` must
// not need gradients of its own parameters (freeze them: only eps moves).
TrackingResult track_frame(const WorldSdf& sdf, const FrameSamples& samples,
                           const Eigen::Matrix4d& T_hat, const TrackingConfig& config);

}  // namespace higs
