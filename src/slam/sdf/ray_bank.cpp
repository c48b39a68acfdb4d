#include "slam/sdf/ray_bank.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <random>
#include <vector>

#include "core/base/error.h"
#include "core/base/tensor_check.h"

namespace higs {
namespace {

// A uniform random subset of k of the indices [0, n), ascending (Floyd's
// algorithm: k draws, one bit per index; a full randperm of the millions of
// rays of a bank cost ~0.4 s per map). mt19937_64 and the modulo draw are
// the same on every platform, so a seed gives the same subset everywhere.
torch::Tensor random_subset(int64_t n, int64_t k, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<bool> chosen(size_t(n), false);
  for (int64_t j = n - k; j < n; ++j) {
    const int64_t t = int64_t(rng() % uint64_t(j + 1));
    chosen[size_t(chosen[size_t(t)] ? j : t)] = true;
  }
  torch::Tensor idx = torch::empty({k}, torch::kInt64);
  int64_t* out = idx.data_ptr<int64_t>();
  for (int64_t i = 0, w = 0; i < n; ++i) {
    if (chosen[size_t(i)]) out[w++] = i;
  }
  return idx;
}

// depth [H,W] -> (dirs [N,3] with z = 1, depth [N]) of the valid pixels.
std::pair<torch::Tensor, torch::Tensor> rgbd_rays(const Frame& f, double lo, double hi) {
  check_tensor(f.depth, "frame.depth", {-1, -1}, torch::kFloat32);
  f.camera.validate("frame " + std::to_string(f.index) + " camera");
  if (f.depth.size(0) != f.camera.height || f.depth.size(1) != f.camera.width) {
    throw Error("frame " + std::to_string(f.index) + " (" + f.source + "): depth is " +
                shape_string(f.depth) + " but the camera is " + std::to_string(f.camera.width) +
                "x" + std::to_string(f.camera.height));
  }
  const auto depth = f.depth.contiguous().reshape({-1});
  const auto valid = (depth > lo).logical_and(depth <= hi).logical_and(depth.isfinite());
  const auto idx = valid.nonzero().squeeze(1);
  const auto dirs = f.camera.ray_directions().reshape({-1, 3}).index_select(0, idx);
  return {dirs.contiguous(), depth.index_select(0, idx).contiguous()};
}

// points [N,3] sensor frame -> (unit dirs [N,3], range [N]).
std::pair<torch::Tensor, torch::Tensor> lidar_rays(const Frame& f, double lo, double hi) {
  check_tensor(f.points, "frame.points", {-1, 3});
  const auto p = f.points.to(torch::kFloat32).contiguous();
  const auto range = p.norm(2, 1);
  const auto valid = (range > lo).logical_and(range <= hi).logical_and(range.isfinite());
  const auto idx = valid.nonzero().squeeze(1);
  const auto r = range.index_select(0, idx);
  return {(p.index_select(0, idx) / r.unsqueeze(1)).contiguous(), r.contiguous()};
}

// LiDAR frames carry points; RGB-D frames a depth image.
bool reads_points(const Frame& f) {
  return f.sensor == SensorKind::kLidar || (f.points.defined() && !f.depth.defined());
}

}  // namespace

int64_t frame_ray_capacity(const Frame& f) {
  if (reads_points(f)) {
    return f.points.defined() ? f.points.size(0) : 0;
  }
  return f.depth.defined() ? f.depth.numel() : 0;
}

void RayBank::add_frame(const Frame& f) {
  std::pair<torch::Tensor, torch::Tensor> rays;
  if (reads_points(f)) {
    if (!f.points.defined()) {
      throw Error("frame " + std::to_string(f.index) + " (" + f.source + "): LiDAR frame without points");
    }
    rays = lidar_rays(f, min_depth_m_, max_depth_m_);
  } else {
    if (!f.depth.defined()) {
      throw Error("frame " + std::to_string(f.index) + " (" + f.source + "): no depth image");
    }
    rays = rgbd_rays(f, min_depth_m_, max_depth_m_);
  }
  const auto& T = f.T_world_sensor;
  auto R = torch::empty({1, 3, 3}, torch::kFloat64);
  auto t = torch::empty({1, 3}, torch::kFloat64);
  auto Ra = R.accessor<double, 3>();
  auto ta = t.accessor<double, 2>();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) Ra[0][i][j] = T(i, j);
    ta[0][i] = T(i, 3);
  }
  append_rays(rays.first, rays.second);
  pending_R_.push_back(R.to(torch::kFloat32));
  pending_t_.push_back(t.to(torch::kFloat32));
  count_.push_back(rays.second.size(0));
  consolidate_needed_ = true;
}

void RayBank::reserve(int64_t rays) {
  if (rays > capacity()) grow_store(rays);
}

int64_t RayBank::capacity() const { return dir_store_.defined() ? dir_store_.size(0) : 0; }

void RayBank::grow_store(int64_t rows) {
  // Fresh storage is only paid for where it is written (pages are touched on
  // first write), so a generous reserve costs address space, not memory.
  auto dirs = torch::empty({rows, 3}, torch::kFloat32);
  auto depth = torch::empty({rows}, torch::kFloat32);
  if (stored_ > 0) {
    dirs.narrow(0, 0, stored_).copy_(dir_store_.narrow(0, 0, stored_));
    depth.narrow(0, 0, stored_).copy_(depth_store_.narrow(0, 0, stored_));
  }
  dir_store_ = dirs;
  depth_store_ = depth;
  store_owner_ = std::make_shared<int>(0);
}

void RayBank::append_rays(const torch::Tensor& dirs, const torch::Tensor& depth) {
  const int64_t k = depth.size(0), need = stored_ + k;
  // A copy of this bank (with_poses) shares the storage: it is never written
  // past the rows both can see, the appending side moves to its own first.
  const bool shared = store_owner_ && store_owner_.use_count() > 1;
  if (!dir_store_.defined() || need > capacity() || shared) grow_store(std::max(need, 2 * capacity()));
  dir_store_.narrow(0, stored_, k).copy_(dirs);
  depth_store_.narrow(0, stored_, k).copy_(depth);
  stored_ = need;
}

void RayBank::consolidate() const {
  if (!consolidate_needed_) return;
  if (R_.defined()) {
    pending_R_.insert(pending_R_.begin(), R_);
    pending_t_.insert(pending_t_.begin(), t_);
  }
  dirs_ = dir_store_.narrow(0, 0, stored_);
  depth_ = depth_store_.narrow(0, 0, stored_);
  R_ = torch::cat(pending_R_);
  t_ = torch::cat(pending_t_);
  pending_R_.clear();
  pending_t_.clear();
  count_t_ = torch::tensor(count_, torch::kInt64);
  offset_ = count_t_.cumsum(0) - count_t_;
  consolidate_needed_ = false;
}

namespace {
void require_frames(int64_t n) {
  if (n == 0) throw Error("RayBank: no frames were added");
}
}  // namespace

RayBank RayBank::with_poses(const torch::Tensor& R, const torch::Tensor& t) const {
  require_frames(num_frames());
  consolidate();
  check_tensor(R, "R_world_sensor", {num_frames(), 3, 3}, torch::kFloat32);
  check_tensor(t, "t_world_sensor", {num_frames(), 3}, torch::kFloat32);
  RayBank out = *this;
  out.R_ = R.contiguous();
  out.t_ = t.contiguous();
  return out;
}

const torch::Tensor& RayBank::dirs() const { require_frames(num_frames()); consolidate(); return dirs_; }
const torch::Tensor& RayBank::depth() const { require_frames(num_frames()); consolidate(); return depth_; }
const torch::Tensor& RayBank::frame_offset() const { require_frames(num_frames()); consolidate(); return offset_; }
const torch::Tensor& RayBank::frame_count() const { require_frames(num_frames()); consolidate(); return count_t_; }
const torch::Tensor& RayBank::R_world_sensor() const { require_frames(num_frames()); consolidate(); return R_; }
const torch::Tensor& RayBank::t_world_sensor() const { require_frames(num_frames()); consolidate(); return t_; }

int64_t RayBank::num_rays() const {
  int64_t n = 0;
  for (int64_t c : count_) n += c;
  return n;
}

torch::Tensor RayBank::frames_with_rays() const {
  return (frame_count() > 0).nonzero().squeeze(1);
}

torch::Tensor RayBank::surface_points(int64_t max_points, uint64_t seed) const {
  const int64_t n = num_rays();
  if (n == 0) return torch::zeros({0, 3}, torch::kFloat32);
  torch::Tensor idx;
  if (n <= max_points) {
    idx = torch::arange(n, torch::kInt64);
  } else {
    idx = random_subset(n, max_points, seed);
  }
  // One pass: each chosen ray's point depth * dir, moved by its frame's pose.
  // idx is increasing, so a chunk finds its first frame once and walks on.
  const auto d = dirs().contiguous(), z = depth().contiguous();
  const auto off = frame_offset().contiguous(), R = R_world_sensor().contiguous(), t = t_world_sensor().contiguous();
  const int64_t k = idx.size(0), nf = off.size(0);
  torch::Tensor out = torch::empty({k, 3}, torch::kFloat32);
  const int64_t* ip = idx.data_ptr<int64_t>();
  const int64_t* op = off.data_ptr<int64_t>();
  const float *dp = d.data_ptr<float>(), *zp = z.data_ptr<float>(), *Rp = R.data_ptr<float>(), *tp = t.data_ptr<float>();
  float* o = out.data_ptr<float>();
  at::parallel_for(0, k, 16384, [&](int64_t begin, int64_t end) {
    int64_t f = std::upper_bound(op, op + nf, ip[begin]) - op - 1;
    for (int64_t i = begin; i < end; ++i) {
      const int64_t r = ip[i];
      while (f + 1 < nf && r >= op[f + 1]) ++f;
      const float x = dp[3 * r] * zp[r], y = dp[3 * r + 1] * zp[r], w = dp[3 * r + 2] * zp[r];
      const float* Rf = Rp + 9 * f;
      const float* tf = tp + 3 * f;
      for (int a = 0; a < 3; ++a) o[3 * i + a] = Rf[3 * a] * x + Rf[3 * a + 1] * y + Rf[3 * a + 2] * w + tf[a];
    }
  });
  return out;
}

}  // namespace higs
