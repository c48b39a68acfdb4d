#include "models/encoders/vl_encoder.h"

#include <ATen/Parallel.h>
#include <torch/csrc/autograd/grad_mode.h>

#include <algorithm>
#include <cmath>

#include "core/base/tensor_check.h"
#include "core/base/unit_rows.h"
#include "models/io/module_file.h"

namespace higs {
namespace {

// The (point, vertex) pairs of the splat: every corner of a point's cell
// that has a row in Q_l.
struct VleSplat {
  torch::Tensor point;   // [M] int64, row of `points`
  torch::Tensor row;     // [M] int64, feature row of the vertex
  torch::Tensor weight;  // [M], trilinear weight of the vertex for the point
  torch::Tensor rel;     // [M,3], (point - vertex) / voxel, in [-1,1]
};

VleSplat vle_splat(const torch::Tensor& pts, const torch::Tensor& q_flat, int64_t nx, int64_t ny,
                   int64_t nz, const Eigen::Vector3d& bounds_min, double voxel_size_m) {
  const auto opts = pts.options().requires_grad(false);
  const torch::Tensor lo = torch::tensor({bounds_min.x(), bounds_min.y(), bounds_min.z()}, opts);
  // Divide by a [3] tensor, as grid_query_reference does, so that points on
  // cell faces land in the same cell as in grid_query.
  const torch::Tensor voxel = torch::full({3}, voxel_size_m, opts);
  const torch::Tensor last_vertex = torch::tensor({double(nx - 1), double(ny - 1), double(nz - 1)}, opts);
  const torch::Tensor u = (pts - lo) / voxel;
  const torch::Tensor inside = (u.ge(0) & u.le(last_vertex)).all(1);  // NaN: outside
  const torch::Tensor u_safe = torch::where(inside.unsqueeze(1), u, torch::zeros_like(u));
  const torch::Tensor cell =
      torch::minimum(torch::floor(u_safe).clamp_min(0), last_vertex - 1).detach();
  const torch::Tensor t = u_safe - cell;  // [P,3] in [0,1]
  const torch::Tensor i0 = cell.to(torch::kInt64);
  const int64_t sx = ny * nz, sy = nz;
  const torch::Tensor base = i0.select(1, 0) * sx + i0.select(1, 1) * sy + i0.select(1, 2);

  std::vector<torch::Tensor> rows, weights, rels;
  for (int k = 0; k < 8; ++k) {
    const int bx = (k >> 2) & 1, by = (k >> 1) & 1, bz = k & 1;
    auto axis_w = [&](int b, int a) { return b ? t.select(1, a) : 1 - t.select(1, a); };
    weights.push_back(axis_w(bx, 0) * axis_w(by, 1) * axis_w(bz, 2));
    rows.push_back(q_flat.index_select(0, base + (bx * sx + by * sy + bz)));
    rels.push_back(t - torch::tensor({double(bx), double(by), double(bz)}, opts));
  }
  const torch::Tensor row_pc = torch::stack(rows, 1);  // [P,8]
  const torch::Tensor valid = (row_pc.ge(0) & inside.unsqueeze(1)).flatten();
  const torch::Tensor sel = valid.nonzero().squeeze(1);  // pair p*8 + corner
  VleSplat s;
  s.point = torch::div(sel, 8, "floor");
  s.row = row_pc.flatten().index_select(0, sel);
  s.weight = torch::stack(weights, 1).flatten().index_select(0, sel);
  s.rel = torch::stack(rels, 1).reshape({-1, 3}).index_select(0, sel);
  return s;
}

// pooled[r] = max over pairs k with row[k] = r of emb[point[k]] * weight[k],
// 0 for rows no pair reaches (the embeddings are >= 0). Threads own channel
// ranges, so every row is written by one thread per channel.
torch::Tensor splat_max_pool(const torch::Tensor& emb, const torch::Tensor& point, const torch::Tensor& row,
                             const torch::Tensor& weight, int64_t rows) {
  const auto e = emb.contiguous();
  const int64_t c = e.size(1), pairs = point.size(0);
  auto pooled = torch::zeros({rows, c}, e.options());
  const auto pt = point.contiguous(), rw = row.contiguous();
  const auto wt = weight.contiguous().to(e.scalar_type());
  AT_DISPATCH_FLOATING_TYPES(e.scalar_type(), "splat_max_pool", [&] {
    const scalar_t* ep = e.data_ptr<scalar_t>();
    const scalar_t* wp = wt.data_ptr<scalar_t>();
    const int64_t* pp = pt.data_ptr<int64_t>();
    const int64_t* rp = rw.data_ptr<int64_t>();
    scalar_t* out = pooled.data_ptr<scalar_t>();
    at::parallel_for(0, c, 16, [&](int64_t c0, int64_t c1) {
      for (int64_t k = 0; k < pairs; ++k) {
        const scalar_t* src = ep + pp[k] * c;
        scalar_t* dst = out + rp[k] * c;
        for (int64_t j = c0; j < c1; ++j) dst[j] = std::max(dst[j], src[j] * wp[k]);
      }
    });
  });
  return pooled;
}

}  // namespace

VlEncoderConfig VlEncoderConfig::cpu() {
  VlEncoderConfig c;
  c.point_mlp_layers = 3;
  c.point_mlp_channels = 128;
  c.fpt.channels = 64;
  c.fpt.heads = 4;
  c.head_hidden = 64;
  return c;
}

VlEncoderConfig VlEncoderConfig::from_json(const Json& j, const std::string& path) {
  VlEncoderConfig c;
  ConfigReader r(j, path);
  r.get("feature_dim", c.feature_dim);
  r.get("point_mlp_layers", c.point_mlp_layers);
  r.get("point_mlp_channels", c.point_mlp_channels);
  r.section("fpt", c.fpt);
  r.get("head_hidden", c.head_hidden);
  r.get("output_dim", c.output_dim);
  r.get("output_scale", c.output_scale);
  r.finish();
  c.validate(path);
  return c;
}

Json VlEncoderConfig::to_json() const {
  return {{"feature_dim", feature_dim},       {"point_mlp_layers", point_mlp_layers},
          {"point_mlp_channels", point_mlp_channels}, {"fpt", fpt.to_json()},
          {"head_hidden", head_hidden},       {"output_dim", output_dim},
          {"output_scale", output_scale}};
}

void VlEncoderConfig::validate(const std::string& path) const {
  auto key = [&](const char* k) { return config_key_path(path, k); };
  config_require(feature_dim > 0, key("feature_dim"), "must be > 0", feature_dim);
  config_require(point_mlp_layers >= 1 && point_mlp_layers <= 16, key("point_mlp_layers"),
                 "must be in [1, 16]", point_mlp_layers);
  config_require(point_mlp_channels > 0, key("point_mlp_channels"), "must be > 0", point_mlp_channels);
  fpt.validate(key("fpt"));
  config_require(head_hidden > 0, key("head_hidden"), "must be > 0", head_hidden);
  config_require(output_dim > 0, key("output_dim"), "must be > 0", output_dim);
  config_require(std::isfinite(output_scale) && output_scale > 0, key("output_scale"), "must be > 0",
                 output_scale);
}

VlEncoderImpl::VlEncoderImpl(VlEncoderConfig config) : config_(std::move(config)) {
  config_.validate("vl_encoder");
  int in = config_.feature_dim;
  for (int l = 0; l < config_.point_mlp_layers; ++l) {
    const bool last = l + 1 == config_.point_mlp_layers;
    const int out = last ? config_.fpt.channels : config_.point_mlp_channels;
    point_linear_.push_back(
        register_module("point_linear" + std::to_string(l), torch::nn::Linear(in, out)));
    point_norm_.push_back(
        register_module("point_norm" + std::to_string(l), torch::nn::BatchNorm1d(out)));
    in = out;
  }
  fpt_ = register_module("fpt", FptBlock(config_.fpt));
  head_hidden_ = register_module("head_hidden", torch::nn::Linear(config_.fpt.channels, config_.head_hidden));
  head_out_ = register_module("head_out", torch::nn::Linear(config_.head_hidden, config_.output_dim));
}

torch::Tensor unit_residual(const torch::Tensor& h, const torch::Tensor& targets) {
  TORCH_CHECK(targets.dim() == 2 && h.dim() == 2 && h.size(1) == targets.size(1) &&
                  (h.size(0) == targets.size(0) || h.size(0) == 1),
              "unit_residual: h must be [P,D] or [1,D] for targets [P,D], got ", h.sizes(), " and ",
              targets.sizes());
  return unit_rows(h) - unit_rows(targets);
}

bool VlEncoderImpl::inference_only() const {
  return !is_training() && !torch::GradMode::is_enabled() && head_out_->weight.device().is_cpu();
}

void VlEncoderImpl::check_level(const torch::Tensor& points, const torch::Tensor& level_index, int64_t rows,
                                const Eigen::Vector3d& bounds_min, double voxel_size_m) const {
  check_tensor(points, "VlEncoder: points", {-1, 3});
  TORCH_CHECK(points.is_floating_point(), "VlEncoder: points must be floating, got ", points.scalar_type());
  check_tensor(level_index, "VlEncoder: level_index", {-1, -1, -1}, torch::kInt32);
  TORCH_CHECK(level_index.size(0) >= 2 && level_index.size(1) >= 2 && level_index.size(2) >= 2,
              "VlEncoder: level_index needs >= 2 vertices per axis, got ", level_index.sizes());
  TORCH_CHECK(rows >= 0, "VlEncoder: rows must be >= 0, got ", rows);
  TORCH_CHECK(std::isfinite(voxel_size_m) && voxel_size_m > 0, "VlEncoder: voxel_size_m must be > 0, got ",
              voxel_size_m);
  TORCH_CHECK(bounds_min.allFinite(), "VlEncoder: bounds_min must be finite");
}

torch::Tensor VlEncoderImpl::forward(const torch::Tensor& points, const torch::Tensor& residual,
                                     const torch::Tensor& level_index, int64_t rows,
                                     const Eigen::Vector3d& bounds_min, double voxel_size_m) {
  check_level(points, level_index, rows, bounds_min, voxel_size_m);
  check_tensor(residual, "VlEncoder: residual", {points.size(0), config_.feature_dim},
               head_out_->weight.scalar_type());
  if (rows == 0) return torch::zeros({0, config_.output_dim}, head_out_->weight.options());
  // 1. Point MLP (App. B.2).
  torch::Tensor emb = torch::zeros({0, config_.fpt.channels}, head_out_->weight.options());
  if (points.size(0) > 0) {
    emb = residual;
    for (size_t l = 0; l < point_linear_.size(); ++l) {
      emb = torch::relu(point_norm_[l]->forward(point_linear_[l]->forward(emb)));
    }
  }
  return encode_vertices(points, emb, level_index, rows, bounds_min, voxel_size_m);
}

torch::Tensor VlEncoderImpl::forward_residual(const torch::Tensor& points, const torch::Tensor& h,
                                              const torch::Tensor& targets, const torch::Tensor& target_rows,
                                              const torch::Tensor& level_index, int64_t rows,
                                              const Eigen::Vector3d& bounds_min, double voxel_size_m) {
  const int64_t n_points = points.dim() == 2 ? points.size(0) : -1;
  if (target_rows.defined()) {
    check_tensor(target_rows, "VlEncoder: target_rows", {n_points}, torch::kInt64);
    TORCH_CHECK(n_points == 0 || (target_rows.min().item<int64_t>() >= 0 &&
                                  target_rows.max().item<int64_t>() < targets.size(0)),
                "VlEncoder: target_rows must index the ", targets.size(0), " rows of the target table");
  }
  if (!inference_only() || n_points == 0) {
    const torch::Tensor y = target_rows.defined() ? targets.index_select(0, target_rows) : targets;
    return forward(points, unit_residual(h, y), level_index, rows, bounds_min, voxel_size_m);
  }
  check_level(points, level_index, rows, bounds_min, voxel_size_m);
  const auto dtype = head_out_->weight.scalar_type();
  check_tensor(targets, "VlEncoder: targets", {target_rows.defined() ? -1 : n_points, config_.feature_dim}, dtype);
  TORCH_CHECK(h.dim() == 2 && (h.size(0) == 1 || h.size(0) == n_points) && h.size(1) == config_.feature_dim &&
                  h.scalar_type() == dtype,
              "VlEncoder: h must be [1 or P, ", config_.feature_dim, "] of the module's type, got ", h.sizes());
  if (rows == 0) return torch::zeros({0, config_.output_dim}, head_out_->weight.options());
  // Layer 0 on the parts: W (h/|h| - y/|y|) = (W h)/|h| - (W y)/|y|; W y once
  // per table row. BatchNorm (eval) folded into a scale and shift, ReLU in place.
  const auto inverse_norm = [](const torch::Tensor& x) { return x.norm(2, 1, true).clamp_min(1e-8).reciprocal(); };
  const auto& w_first = point_linear_[0]->weight;
  torch::Tensor emb = targets.matmul(w_first.t()).mul_(inverse_norm(targets)).neg_();
  if (target_rows.defined()) emb = emb.index_select(0, target_rows);
  emb.add_(h.matmul(w_first.t()).mul_(inverse_norm(h)));
  for (size_t l = 0; l < point_linear_.size(); ++l) {
    if (l > 0) emb = emb.matmul(point_linear_[l]->weight.t());
    const auto& bn = point_norm_[l];
    const auto scale = bn->weight * (bn->running_var + bn->options.eps()).rsqrt();
    emb.mul_(scale).add_(bn->bias + (point_linear_[l]->bias - bn->running_mean) * scale).relu_();
  }
  return encode_vertices(points, emb, level_index, rows, bounds_min, voxel_size_m);
}

torch::Tensor VlEncoderImpl::encode_vertices(const torch::Tensor& points, const torch::Tensor& emb,
                                             const torch::Tensor& level_index, int64_t rows,
                                             const Eigen::Vector3d& bounds_min, double voxel_size_m) {
  const torch::Tensor& w0 = head_out_->weight;
  const auto opts = w0.options().requires_grad(false);
  const int64_t channels = config_.fpt.channels;
  const int64_t nx = level_index.size(0), ny = level_index.size(1), nz = level_index.size(2);

  // Allocated vertices: lattice coordinates of every feature row.
  const torch::Tensor q_flat = level_index.to(w0.device()).reshape({-1}).to(torch::kInt64);
  const torch::Tensor lin = q_flat.ge(0).nonzero().squeeze(1);
  const torch::Tensor row_of = q_flat.index_select(0, lin);
  TORCH_CHECK(lin.size(0) == rows, "VlEncoder: level_index holds ", lin.size(0), " rows, expected ", rows);
  TORCH_CHECK(row_of.max().item<int64_t>() < rows &&
                  torch::bincount(row_of, {}, rows).eq(1).all().item<bool>(),
              "VlEncoder: level_index must use every row in [0, ", rows, ") exactly once");
  const torch::Tensor ijk_of_lin =
      torch::stack({torch::div(lin, ny * nz, "floor"), torch::div(lin, nz, "floor").remainder(ny),
                    lin.remainder(nz)}, 1);
  const torch::Tensor vertex_ijk =
      torch::zeros({rows, 3}, opts.dtype(torch::kInt64)).index_copy_(0, row_of, ijk_of_lin);
  const torch::Tensor neighbours = hash_neighbours(vertex_ijk, config_.fpt.radius);

  const VleSplat s =
      vle_splat(points.to(w0.options()), q_flat, nx, ny, nz, bounds_min, voxel_size_m);

  // 2. Trilinear splat + max pool per vertex. The embeddings are >= 0 (ReLU),
  // so the zero rows of vertices no point reached are the pool's identity.
  // scatter_reduce "amax" has autograd in torch 1.13 (the gradient goes to
  // the maximal entries, split evenly between ties); inference takes one raw
  // pass without the [pairs, C] products.
  const torch::Tensor pooled =
      emb.size(0) == 0 ? torch::zeros({rows, channels}, w0.options())
      : inference_only() ? splat_max_pool(emb, s.point, s.row, s.weight, rows)
                         : torch::zeros({rows, channels}, w0.options())
                               .scatter_reduce(0, s.row.unsqueeze(1).expand({-1, channels}),
                                               emb.index_select(0, s.point) * s.weight.unsqueeze(1), "amax",
                                               /*include_self=*/false);
  // 3. Centroid offset (c_i - v_i) / voxel as a trilinear-weighted mean.
  const torch::Tensor w_sum = torch::zeros({rows}, w0.options()).index_add(0, s.row, s.weight);
  const torch::Tensor rel_sum =
      torch::zeros({rows, 3}, w0.options()).index_add(0, s.row, s.rel * s.weight.unsqueeze(1));
  const torch::Tensor offset = rel_sum / w_sum.clamp_min(1e-12).unsqueeze(1);  // 0 where unreached
  // 4-5. FPT block and head.
  const torch::Tensor h = fpt_->forward(pooled, offset, neighbours);
  return head_out_->forward(torch::relu(head_hidden_->forward(h))) * config_.output_scale;
}

void save_vl_encoder(const std::string& path, VlEncoder& encoder) {
  save_module_file(path, *encoder, "vl_encoder", encoder->config().to_json());
}

VlEncoder load_vl_encoder(const std::string& path, torch::Device device) {
  VlEncoder encoder{nullptr};
  read_module_file(path, "vl_encoder", "encoder",
                   [&](const Json& config, torch::serialize::InputArchive& archive) {
                     encoder = VlEncoder(VlEncoderConfig::from_json(config, "config"));
                     encoder->load(archive);
                   });
  encoder->to(device);
  return encoder;
}

}  // namespace higs
