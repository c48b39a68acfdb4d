#include "core/synth/trajectory.h"

#include <cmath>

#include "core/base/error.h"
#include "core/synth/random.h"
#include "core/synth/sdf.h"

namespace higs::synth {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

// Scene SDF at many points (one batched call).
std::vector<double> sdf_at(const SynthGeometry& g, const std::vector<Vector3d>& pts) {
  torch::Tensor t = torch::empty({static_cast<int64_t>(pts.size()), 3}, torch::kFloat32);
  float* p = t.data_ptr<float>();
  for (size_t i = 0; i < pts.size(); ++i) {
    for (int k = 0; k < 3; ++k) p[3 * i + k] = static_cast<float>(pts[i][k]);
  }
  const torch::Tensor d = geometry_sdf(g, t);
  const float* q = d.data_ptr<float>();
  return std::vector<double>(q, q + pts.size());
}

// Moves xy points away from surfaces until every height in `heights` has at
// least `need` clearance (gradient of the min-over-heights SDF, finite differences).
void push_free(const SynthGeometry& g, std::vector<Vector2d>& xy, const std::vector<double>& heights,
               double need) {
  constexpr double kStep = 0.05;
  const Vector2d offs[5] = {{0, 0}, {kStep, 0}, {-kStep, 0}, {0, kStep}, {0, -kStep}};
  for (int it = 0; it < 40; ++it) {
    std::vector<Vector3d> pts;
    for (const auto& p : xy) {
      for (const auto& o : offs) {
        for (double h : heights) pts.emplace_back(p.x() + o.x(), p.y() + o.y(), h);
      }
    }
    const std::vector<double> s = sdf_at(g, pts);
    const size_t nh = heights.size();
    bool moved = false;
    for (size_t i = 0; i < xy.size(); ++i) {
      double m[5];
      for (int o = 0; o < 5; ++o) {
        m[o] = 1e9;
        for (size_t h = 0; h < nh; ++h) m[o] = std::min(m[o], s[(i * 5 + o) * nh + h]);
      }
      if (m[0] >= need) continue;
      Vector2d grad((m[1] - m[2]) / (2 * kStep), (m[3] - m[4]) / (2 * kStep));
      if (grad.norm() < 1e-6) continue;
      xy[i] += grad.normalized() * std::min(0.3, need - m[0] + 0.02);
      moved = true;
    }
    if (!moved) return;
  }
}

}  // namespace

Eigen::Matrix4d camera_from_forward(const Vector3d& eye, const Vector3d& forward) {
  const Vector3d f = forward.normalized();
  const Vector3d right = f.cross(Vector3d::UnitZ()).normalized();  // OpenCV x
  const Vector3d down = f.cross(right);                             // OpenCV y
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.block<3, 1>(0, 0) = right;
  T.block<3, 1>(0, 1) = down;
  T.block<3, 1>(0, 2) = f;
  T.block<3, 1>(0, 3) = eye;
  return T;
}

Eigen::Matrix4d look_at_cam(const Vector3d& eye, const Vector3d& target) {
  return camera_from_forward(eye, target - eye);
}

std::vector<Vector2d> closed_spline(const std::vector<Vector2d>& control, int n) {
  const int k = static_cast<int>(control.size());
  if (k < 3 || n <= 0) throw Error("closed_spline: need >= 3 control points and n > 0");
  constexpr int kSub = 64;
  std::vector<Vector2d> dense;
  for (int i = 0; i < k; ++i) {
    const Vector2d& p0 = control[(i + k - 1) % k];
    const Vector2d& p1 = control[i];
    const Vector2d& p2 = control[(i + 1) % k];
    const Vector2d& p3 = control[(i + 2) % k];
    for (int s = 0; s < kSub; ++s) {
      const double t = static_cast<double>(s) / kSub, t2 = t * t, t3 = t2 * t;
      // Uniform Catmull-Rom (Catmull & Rom 1974), C1 continuous.
      dense.push_back(0.5 * ((2 * p1) + (-p0 + p2) * t + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t2 +
                             (-p0 + 3 * p1 - 3 * p2 + p3) * t3));
    }
  }
  dense.push_back(dense.front());
  std::vector<double> arc(dense.size(), 0.0);
  for (size_t i = 1; i < dense.size(); ++i) arc[i] = arc[i - 1] + (dense[i] - dense[i - 1]).norm();
  std::vector<Vector2d> out;
  size_t j = 0;
  for (int i = 0; i < n; ++i) {
    const double s = arc.back() * i / n;
    while (j + 2 < arc.size() && arc[j + 1] < s) ++j;
    const double seg = arc[j + 1] - arc[j];
    const double a = seg > 0 ? (s - arc[j]) / seg : 0.0;
    out.push_back(dense[j] + a * (dense[j + 1] - dense[j]));
  }
  return out;
}

Trajectory generate_trajectory(const IndoorScene& scene, const TrajectoryConfig& cfg,
                               uint64_t seed) {
  cfg.validate("trajectory");
  const SynthGeometry g = make_indoor_geometry(scene);
  Rng rng(derive_seed(seed, 11));
  const double h_mid = 0.5 * (cfg.min_height_m + cfg.max_height_m);
  const double h_amp = 0.5 * (cfg.max_height_m - cfg.min_height_m);
  const std::vector<double> heights{cfg.min_height_m, h_mid, cfg.max_height_m};
  const double need = cfg.clearance_m + 0.15;  // slack for the spline between control points
  // Rooms by decreasing floor area (doorways excluded).
  std::vector<int> rooms;
  for (size_t i = 0; i < scene.rooms.size(); ++i) {
    if (!scene.rooms[i].is_doorway) rooms.push_back(static_cast<int>(i));
  }
  std::stable_sort(rooms.begin(), rooms.end(), [&](int a, int b) {
    return (scene.rooms[a].max - scene.rooms[a].min).prod() > (scene.rooms[b].max - scene.rooms[b].min).prod();
  });
  const bool tour = cfg.type == "room_tour";
  const int dense_n = std::max(1000, 4 * cfg.num_poses);
  for (int attempt = 0; attempt < 24; ++attempt) {
    const Room& r = scene.rooms[rooms[static_cast<size_t>(attempt / 8) % rooms.size()]];
    const Vector2d c = 0.5 * (r.min + r.max), half = 0.5 * (r.max - r.min);
    const double inset = 0.8 + 0.1 * (attempt % 8);
    std::vector<Vector2d> control;
    Vector2d centre = c;
    if (tour) {
      const int k = 10;
      const double phase = rng.uniform(0, 2 * kPi);
      for (int i = 0; i < k; ++i) {
        const double a = phase + 2 * kPi * i / k, f = rng.uniform(0.8, 1.0);
        control.emplace_back(c.x() + f * std::max(0.2, half.x() - inset) * std::cos(a),
                             c.y() + f * std::max(0.2, half.y() - inset) * std::sin(a));
      }
    } else {
      const double a = rng.uniform(0, 2 * kPi);
      std::vector<Vector2d> one{c + rng.uniform(0, 0.5) * Vector2d(std::cos(a), std::sin(a))};
      push_free(g, one, heights, need + 0.15);
      centre = one[0];
      for (int i = 0; i < 8; ++i) {  // a small circle: some parallax while turning
        const double b = 2 * kPi * i / 8;
        control.push_back(centre + 0.15 * Vector2d(std::cos(b), std::sin(b)));
      }
    }
    push_free(g, control, heights, need);
    const std::vector<Vector2d> path = closed_spline(control, dense_n);
    std::vector<Vector3d> eyes;
    for (int i = 0; i < dense_n; ++i) {
      const double s = static_cast<double>(i) / dense_n;
      eyes.emplace_back(path[i].x(), path[i].y(), h_mid + h_amp * std::sin(2 * kPi * 2 * s));
    }
    const std::vector<double> d = sdf_at(g, eyes);
    bool ok = true;
    for (double v : d) ok = ok && v >= cfg.clearance_m;
    if (!ok) continue;
    Trajectory traj;
    const double phase = rng.uniform(0, 2 * kPi);
    // Room tour: look to the left of the (smoothed) path tangent by
    // look_inward * 90 deg; the loop runs counter-clockwise, so left is inward.
    const double turn = cfg.look_inward * kPi / 2;
    // Viewing direction: the path tangent low-passed twice with a box of
    // +-1/16 loop (a triangle filter), so kinks where control points were
    // pushed out of obstacles do not jerk the camera.
    std::vector<Vector2d> heading(dense_n);
    for (int k = 0; k < dense_n; ++k) {
      heading[k] = (path[(k + 1) % dense_n] - path[(k + dense_n - 1) % dense_n]).normalized();
    }
    const int w = std::max(2, dense_n / 16);
    for (int pass = 0; pass < 2; ++pass) {
      std::vector<Vector2d> box(dense_n, Vector2d::Zero());
      Vector2d acc = Vector2d::Zero();
      for (int m = -w; m <= w; ++m) acc += heading[(m + dense_n) % dense_n];
      for (int k = 0; k < dense_n; ++k) {
        box[k] = acc;
        acc += heading[(k + w + 1) % dense_n] - heading[(k - w + dense_n) % dense_n];
      }
      for (int k = 0; k < dense_n; ++k) heading[k] = box[k].normalized();
    }
    for (int i = 0; i < cfg.num_poses; ++i) {
      const double s = (tour ? cfg.loops : 1.0) * i / cfg.num_poses;  // loop fraction
      const double sf = s - std::floor(s);
      const int j = static_cast<int>(sf * dense_n) % dense_n;
      const Vector3d& eye = eyes[j];
      Vector2d dir;
      if (tour) {
        const Vector2d& tangent = heading[j];
        dir = Vector2d(std::cos(turn) * tangent.x() - std::sin(turn) * tangent.y(),
                       std::sin(turn) * tangent.x() + std::cos(turn) * tangent.y());
      } else {
        const double yaw = phase + 2 * kPi * cfg.look_around_turns * i / cfg.num_poses;
        dir = Vector2d(std::cos(yaw), std::sin(yaw));
      }
      const double pitch = (cfg.pitch_deg + cfg.pitch_amplitude_deg * std::sin(2 * kPi * 3 * s)) * kPi / 180;
      const Vector3d fwd(std::cos(pitch) * dir.x(), std::cos(pitch) * dir.y(), std::sin(pitch));
      traj.T_world_cam.push_back(camera_from_forward(eye, fwd));
      traj.timestamps_s.push_back(i / cfg.rate_hz);
    }
    return traj;
  }
  throw Error("synthetic scene " + std::to_string(scene.seed) + ": no " + cfg.type +
              " trajectory with clearance_m = " + std::to_string(cfg.clearance_m) + " found");
}

}  // namespace higs::synth
