#include "models/encoders/vl_encoder.h"

#include <cmath>

#include "core/base/tensor_check.h"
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

torch::Tensor VlEncoderImpl::forward(const torch::Tensor& points, const torch::Tensor& residual,
                                     const torch::Tensor& level_index, int64_t rows,
                                     const Eigen::Vector3d& bounds_min, double voxel_size_m) {
  const torch::Tensor& w0 = head_out_->weight;
  const auto opts = w0.options().requires_grad(false);
  const int64_t channels = config_.fpt.channels;
  check_tensor(points, "VlEncoder: points", {-1, 3});
  TORCH_CHECK(points.is_floating_point(), "VlEncoder: points must be floating, got ", points.scalar_type());
  const int64_t n_points = points.size(0);
  check_tensor(residual, "VlEncoder: residual", {n_points, config_.feature_dim}, w0.scalar_type());
  check_tensor(level_index, "VlEncoder: level_index", {-1, -1, -1}, torch::kInt32);
  const int64_t nx = level_index.size(0), ny = level_index.size(1), nz = level_index.size(2);
  TORCH_CHECK(nx >= 2 && ny >= 2 && nz >= 2, "VlEncoder: level_index needs >= 2 vertices per axis, got ",
              level_index.sizes());
  TORCH_CHECK(rows >= 0, "VlEncoder: rows must be >= 0, got ", rows);
  TORCH_CHECK(std::isfinite(voxel_size_m) && voxel_size_m > 0, "VlEncoder: voxel_size_m must be > 0, got ",
              voxel_size_m);
  TORCH_CHECK(bounds_min.allFinite(), "VlEncoder: bounds_min must be finite");
  if (rows == 0) return torch::zeros({0, config_.output_dim}, w0.options());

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

  // 1. Point MLP (App. B.2).
  torch::Tensor emb = residual;
  if (n_points == 0) {
    emb = torch::zeros({0, channels}, w0.options());
  } else {
    for (size_t l = 0; l < point_linear_.size(); ++l) {
      emb = torch::relu(point_norm_[l]->forward(point_linear_[l]->forward(emb)));
    }
  }
  // 2. Trilinear splat + max pool per vertex. The embeddings are >= 0 (ReLU),
  // so the zero rows of vertices no point reached are the pool's identity.
  // scatter_reduce "amax" has autograd in torch 1.13 (the gradient goes to
  // the maximal entries, split evenly between ties).
  const torch::Tensor contrib = emb.index_select(0, s.point) * s.weight.unsqueeze(1);
  const torch::Tensor pooled = torch::zeros({rows, channels}, w0.options())
                                   .scatter_reduce(0, s.row.unsqueeze(1).expand({-1, channels}), contrib,
                                                   "amax", /*include_self=*/false);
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
