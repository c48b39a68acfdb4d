#include "models/export/torchscript_export.h"

#include <Eigen/LU>
#include <sstream>

#include "core/base/error.h"
#include "core/base/file_util.h"
#include "core/map/map_file.h"

namespace higs {
namespace {

// A CPU copy that shares nothing with the live module and builds no graph.
torch::Tensor frozen_copy(const torch::Tensor& t) {
  return t.detach().to(torch::kCPU).clone().contiguous();
}

// "$" in a TorchScript template stands for the name prefix of the grid it
// reads: "" for the SDF grid (bounds_min, level<l>_features, _level,
// features), "vl_" for the vision-language grid (vl_bounds_min, ...), so both
// grids share one query source.
std::string with_prefix(const std::string& source, const std::string& prefix) {
  std::string s = source;
  for (size_t i = s.find('$'); i != std::string::npos; i = s.find('$', i + prefix.size())) {
    s.replace(i, 1, prefix);
  }
  return s;
}

// Trilinear interpolation of one level (Eq. 1), written as the slow
// reference of the fused op (core/grid_query_reference.cpp): the 8 corners
// one after the other, corner bit 2 = +x, bit 1 = +y, bit 0 = +z, summed in
// the same order. `p` holds in-bounds points (outside rows moved to
// bounds_min and masked by `inside`); the cell index is detached so the
// point gradient flows through the weights only, as in the fused backward.
// Division by a [3] tensor keeps true division (ATen would turn a scalar
// divisor into a reciprocal multiply and move points on cell faces).
constexpr const char* kLevelSource = R"JIT(
def _$level(self, p: Tensor, inside: Tensor, F: Tensor, Q: Tensor, voxel: Tensor,
           last_cell: Tensor, sx: int, sy: int, sparse: bool) -> Tensor:
    n = p.size(0)
    out = torch.zeros([n, F.size(1)], dtype=F.dtype, device=F.device)
    if F.size(0) == 0 or n == 0:
        return out
    u = (p - self.$bounds_min) / voxel
    cell = torch.minimum(torch.maximum(torch.floor(u), torch.zeros_like(u)), last_cell).detach()
    t = u - cell
    i0 = cell.long()
    base = i0[:, 0] * sx + i0[:, 1] * sy + i0[:, 2]
    q = Q.reshape([-1])
    for k in range(8):
        bx = (k >> 2) & 1
        by = (k >> 1) & 1
        bz = k & 1
        wx = t[:, 0] if bx == 1 else 1 - t[:, 0]
        wy = t[:, 1] if by == 1 else 1 - t[:, 1]
        wz = t[:, 2] if bz == 1 else 1 - t[:, 2]
        w = wx * wy * wz
        rows = base + (bx * sx + by * sy + bz)
        if sparse:
            rows = q.index_select(0, rows).long()
        valid = inside & (rows >= 0)
        gathered = F.index_select(0, rows.clamp_min(0))
        out = out + gathered * (w * valid.to(w.dtype)).unsqueeze(1)
    return out
)JIT";

// Same transform as SdfField::to_submap, in the points' dtype.
constexpr const char* kToSubmapSource = R"JIT(
def to_submap(self, points: Tensor) -> Tensor:
    assert points.dim() == 2 and points.size(1) == 3, "HigsSdfMap: points must be [N,3]"
    assert points.is_floating_point() and points.element_size() >= 4, "HigsSdfMap: points must be float32 or float64"
    return torch.addmm(self.t_submap_world.to(points.dtype), points,
                       self.R_submap_world.to(points.dtype).t())
)JIT";

// Answers outside knowledge are marked: a point outside every grid box, or
// with a NaN / inf coordinate, gets SDF NaN and gradient 0 (the features
// there are zero and the decoder would answer a small, plausible distance).
constexpr const char* kForwardSource = R"JIT(
def forward(self, points: Tensor) -> Tensor:
    sdf = self.decoder.forward(self.features(points))
    return torch.where(self.inside(points), sdf, torch.full_like(sdf, float("nan")))

def sdf_and_gradient(self, points: Tensor) -> Tuple[Tensor, Tensor]:
    x = points.detach().clone().requires_grad_(True)
    sdf = self.forward(x)
    if x.size(0) == 0:
        return sdf.detach(), torch.zeros_like(x)
    grads = torch.autograd.grad([sdf.sum()], [x])
    g = grads[0]
    assert g is not None, "HigsSdfMap.sdf_and_gradient: call with grad mode enabled"
    return sdf.detach(), g
)JIT";

// h_vl(x) = D_vl(f(x)) at unit norm, as VlField::features_no_grad.
constexpr const char* kVlSource = R"JIT(
def vl(self, points: Tensor) -> Tensor:
    f = self.vl_decoder.forward(self.vl_features(points))
    return f / f.norm(2, 1, True).clamp_min(1e-8)
)JIT";

// level_cells_allocated (models/fields/vl_field.h) of one level in the same
// float64 steps, with the fused query's rules: inside the bounds
// [lo, hi_bound], lower cell corner floor((p - lo) / voxel) clamped to
// [0, last_cell], and on a sparse level all 8 corners holding a feature row.
constexpr const char* kVlAllocatedSource = R"JIT(
def _vl_allocated(self, p: Tensor, lo: Tensor, hi_bound: Tensor, voxel: float, last_cell: Tensor, Q: Tensor,
                  sx: int, sy: int, sparse: bool) -> Tensor:
    ok = ((p >= lo) & (p <= hi_bound)).all(1)
    if not sparse:
        return ok
    hi = last_cell.long()
    u = torch.nan_to_num((p - lo) / voxel, 0.0)
    c = torch.minimum(torch.floor(u).long().clamp_min(0), hi)
    base = c[:, 0] * sx + c[:, 1] * sy + c[:, 2]
    q = Q.reshape([-1])
    for k in range(8):
        rows = base + (((k >> 2) & 1) * sx + ((k >> 1) & 1) * sy + (k & 1))
        ok = ok & (q.index_select(0, rows) >= 0)
    return ok
)JIT";

// The generated body of $features(): one _$level call per level, constants
// (strides, sparsity, disabled levels) written into the source.
std::string features_source(const HierarchicalGridImpl& grid, const std::string& prefix) {
  const GridSpec& spec = grid.spec();
  std::ostringstream s;
  s << "def $features(self, points: Tensor) -> Tensor:\n"
    << "    p = self.to_submap(points).to(self.$bounds_min.dtype)\n"
    << "    inside = ((p >= self.$bounds_min) & (p <= self.$bounds_max)).all(1)\n"
    << "    p = torch.where(inside.unsqueeze(1), p, self.$bounds_min)\n";
  for (int l = 0; l < spec.num_levels(); ++l) {
    const auto r = spec.resolution(l);
    const LevelSpec& ls = spec.levels[l];
    s << "    f" << l << " = ";
    if (!grid.level_enabled(l)) {
      s << "torch.zeros([p.size(0), " << ls.feature_dim
        << "], dtype=p.dtype, device=p.device)\n";
      continue;
    }
    s << "self._$level(p, inside, self.$" << grid_level_name(l, "features") << ", self.$"
      << grid_level_name(l, "index") << ", self.$" << grid_level_name(l, "voxel") << ", self.$"
      << grid_level_name(l, "last_cell") << ", " << r[1] * r[2] << ", " << r[2] << ", "
      << (ls.sparse ? "True" : "False") << ")\n";
  }
  s << "    return torch.cat([";
  for (int l = 0; l < spec.num_levels(); ++l) s << (l ? ", f" : "f") << l;
  s << "], 1)\n";
  return with_prefix(s.str(), prefix);
}

// vl_observed(): VlField::observed, every level's cell fully allocated.
std::string vl_observed_source(const GridSpec& spec) {
  std::ostringstream s;
  s.precision(17);  // voxel sizes as the same doubles
  s << "def vl_observed(self, points: Tensor) -> Tensor:\n"
    << "    p = self.to_submap(points).to(self.vl_bounds_min_f64.dtype)\n";
  for (int l = 0; l < spec.num_levels(); ++l) {
    const auto r = spec.resolution(l);
    s << (l ? "    ok = ok & " : "    ok = ") << "self._vl_allocated(p, self.vl_bounds_min_f64, self.vl_bounds_max_f64, "
      << spec.levels[l].voxel_size_m << ", self.vl_"
      << grid_level_name(l, "last_cell") << ", self.vl_" << grid_level_name(l, "index") << ", "
      << r[1] * r[2] << ", " << r[2] << ", " << (spec.levels[l].sparse ? "True" : "False") << ")\n";
  }
  s << "    return ok\n";
  return s.str();
}

// Parameters linear<i>_weight / linear<i>_bias of an MLP's Linear layers.
void add_linear_parameters(torch::jit::Module& m,
                           const std::vector<std::pair<torch::Tensor, torch::Tensor>>& layers) {
  for (size_t i = 0; i < layers.size(); ++i) {
    const std::string p = "linear" + std::to_string(i);
    m.register_parameter(p + "_weight", frozen_copy(layers[i].first), false);
    m.register_parameter(p + "_bias", frozen_copy(layers[i].second), false);
  }
}

// forward() of an MLP over those parameters: `activation` (TorchScript
// lines on x) between the layers, `ret` the returned expression.
std::string mlp_source(const std::string& name, int64_t input_dim, size_t layers,
                       const std::string& activation, const std::string& ret) {
  std::ostringstream s;
  s << "def forward(self, features: Tensor) -> Tensor:\n"
    << "    assert features.dim() == 2 and features.size(1) == " << input_dim << ", \"" << name
    << ": features must be [N, " << input_dim << "]\"\n"
    << "    x = features\n";
  for (size_t i = 0; i < layers; ++i) {
    s << "    x = torch.addmm(self.linear" << i << "_bias, x, self.linear" << i << "_weight.t())\n";
    if (i + 1 < layers) s << activation;
  }
  s << "    return " << ret << "\n";
  return s.str();
}

std::string decoder_source(const SdfDecoderImpl& decoder) {
  const SdfDecoderConfig& c = decoder.config();
  std::ostringstream a;
  a.precision(17);
  if (c.activation == "relu") {
    a << "    x = torch.relu(x)\n";
  } else {
    // torch::softplus(x, beta) with its default threshold 20, spelled out
    // (aten::softplus has no name both TorchScript front ends resolve);
    // the clamp keeps exp finite so the unused branch has no NaN gradient.
    a << "    z = x * " << c.softplus_beta << "\n"
      << "    x = torch.where(z > 20.0, x, torch.log1p(torch.exp(torch.clamp(z, max=20.0))) / "
      << c.softplus_beta << ")\n";
  }
  return mlp_source("HigsSdfDecoder", c.input_dim, decoder.layers().size(), a.str(), "x.squeeze(1)");
}

torch::Tensor vec3(const Eigen::Vector3d& v, torch::Dtype dtype) {
  return torch::tensor({v.x(), v.y(), v.z()}, torch::kFloat64).to(dtype);
}

torch::Tensor last_cell(const std::array<int64_t, 3>& r, torch::Dtype dtype) {
  return torch::tensor({double(r[0] - 2), double(r[1] - 2), double(r[2] - 2)}, torch::kFloat64).to(dtype);
}

void save_module(const torch::jit::Module& module, const std::string& path) {
  std::ostringstream bytes;
  try {
    module.save(bytes);
  } catch (const c10::Error& e) {
    throw Error("cannot serialise TorchScript module for '" + path +
                "': " + e.what_without_backtrace());
  }
  write_file_atomic(path, bytes.str());
}

// One grid's buffers, parameters, $grid_spec and the methods _$level and
// $features() (prefix as with_prefix); `m` must already have to_submap.
void add_grid_members(torch::jit::Module& m, const HierarchicalGridImpl& grid, const std::string& prefix) {
  const GridSpec& spec = grid.spec();
  const torch::Dtype dtype = grid.level_features(0).scalar_type();
  m.register_buffer(prefix + "bounds_min", vec3(spec.bounds_min, dtype));
  m.register_buffer(prefix + "bounds_max", vec3(spec.bounds_max, dtype));
  for (int l = 0; l < spec.num_levels(); ++l) {
    const auto r = spec.resolution(l);
    const LevelSpec& ls = spec.levels[l];
    m.register_parameter(prefix + grid_level_name(l, "features"), frozen_copy(grid.level_features(l)), false);
    m.register_buffer(prefix + grid_level_name(l, "index"),
                      ls.sparse ? frozen_copy(grid.level_index(l)) : torch::zeros({0}, torch::kInt32));
    m.register_buffer(prefix + grid_level_name(l, "voxel"), torch::full({3}, ls.voxel_size_m, dtype));
    m.register_buffer(prefix + grid_level_name(l, "last_cell"), last_cell(r, dtype));
  }
  m.register_attribute(prefix + "grid_spec", c10::StringType::get(), c10::IValue(spec.to_json().dump()));
  // Callees first: define() compiles against the methods defined so far.
  m.define(with_prefix(kLevelSource, prefix));
  m.define(features_source(grid, prefix));
}

// Buffers, parameters and the methods to_submap, _level and features() of one
// submap's SDF grid, added to `m` (the map itself, or one submodule per submap).
void add_submap_members(torch::jit::Module& m, SdfField& field) {
  const Eigen::Matrix4d T = field->T_world_submap().inverse();
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> R = T.topLeftCorner<3, 3>();
  m.register_buffer("R_submap_world",
                    torch::from_blob(const_cast<double*>(R.data()), {3, 3}, torch::kFloat64)
                        .to(torch::kFloat32));
  m.register_buffer("t_submap_world", vec3(T.topRightCorner<3, 1>(), torch::kFloat32));
  m.define(kToSubmapSource);
  add_grid_members(m, *field->grid(), "");
}

// The VL grid of one submap (prefix "vl_", in the submap frame like the SDF
// grid, so after add_submap_members) with vl_features() and vl_observed().
void add_vl_members(torch::jit::Module& m, const HierarchicalGrid& vl) {
  add_grid_members(m, *vl, "vl_");
  m.register_buffer("vl_bounds_min_f64", vec3(vl->spec().bounds_min, torch::kFloat64));
  m.register_buffer("vl_bounds_max_f64", vec3(vl->spec().bounds_max, torch::kFloat64));
  m.define(kVlAllocatedSource);
  m.define(vl_observed_source(vl->spec()));
}

// A given VL decoder must fit the map: VL grids of its input width, mapped
// with it (unless allow_other). No decoder: nothing to check (SDF only).
void check_vl_decoder(const SdfMap& map, const VlDecoder& vl_decoder, bool allow_other) {
  if (!vl_decoder) return;
  if (!map.has_vl()) {
    throw Error("make_torchscript_map: a VL decoder was given but the map has no vision-language grid (\"vl\")");
  }
  const std::string hash = module_content_hash(*vl_decoder);
  if (!allow_other && hash != map.vl_decoder_hash) {
    throw Error("make_torchscript_map: the map's VL grids were mapped with VL decoder " + map.vl_decoder_hash +
                ", not with the given one (" + hash + ")");
  }
  for (size_t i = 0; i < map.submaps.size(); ++i) {
    const HierarchicalGrid& g = map.submaps[i].vl;
    if (g && g->spec().total_feature_dim() != vl_decoder->config().input_dim) {
      throw Error("make_torchscript_map: VL decoder input_dim " + std::to_string(vl_decoder->config().input_dim) +
                  " does not match the feature width " + std::to_string(g->spec().total_feature_dim()) +
                  " of submap " + std::to_string(i) + "'s VL grid");
    }
  }
}

// vl_decoder, vl() and has_vl on a map module whose vl_features() and
// vl_observed() are defined (or has_vl = False without a decoder).
void add_vl_head(torch::jit::Module& m, const VlDecoder& vl_decoder) {
  m.register_attribute("has_vl", c10::BoolType::get(), c10::IValue(bool(vl_decoder)));
  if (!vl_decoder) return;
  VlDecoder d = vl_decoder;
  m.register_module("vl_decoder", make_torchscript_vl_decoder(d));
  m.define(kVlSource);
}

// inside(points) and observed(points) of one submap of a fused map: the box
// test, and the observed grid's rule (all 8 vertices marked; the box without one).
void add_submap_masks(torch::jit::Module& m, const HierarchicalGrid& observed, torch::Dtype dtype) {
  m.define(R"JIT(
def inside(self, points: Tensor) -> Tensor:
    p = self.to_submap(points).to(self.bounds_min.dtype)
    return ((p >= self.bounds_min) & (p <= self.bounds_max)).all(1)
)JIT");
  if (!observed) {
    m.define("def observed(self, points: Tensor) -> Tensor:\n    return self.inside(points)\n");
    return;
  }
  const GridSpec& spec = observed->spec();
  const auto r = spec.resolution(0);
  m.register_buffer("observed_bounds_min", vec3(spec.bounds_min, dtype));
  m.register_buffer("observed_bounds_max", vec3(spec.bounds_max, dtype));
  m.register_buffer("observed_marks", frozen_copy(observed->level_features(0)).to(dtype));
  m.register_buffer("observed_voxel", torch::full({3}, spec.levels[0].voxel_size_m, dtype));
  m.register_buffer("observed_last_cell", last_cell(r, dtype));
  std::ostringstream s;
  s << "def observed(self, points: Tensor) -> Tensor:\n"
    << "    p = self.to_submap(points).to(self.observed_bounds_min.dtype)\n"
    << "    inside = ((p >= self.observed_bounds_min) & (p <= self.observed_bounds_max)).all(1)\n"
    << "    p = torch.where(inside.unsqueeze(1), p, self.observed_bounds_min) - self.observed_bounds_min + self.bounds_min\n"
    << "    v = self._level(p, inside, self.observed_marks, self.level0_index, self.observed_voxel, "
    << "self.observed_last_cell, " << r[1] * r[2] << ", " << r[2] << ", False)\n"
    << "    return (v.squeeze(1) > 1.0 - 1e-4) & self.inside(points)\n";
  m.define(s.str());
}

// vl_features / vl_observed of a fused map over the submaps `with_vl` (in map
// order): the first submap whose VL cells are allocated at a point gives its
// features; where none is, the first of them (as its VlField would).
std::string fused_vl_source(const std::vector<size_t>& with_vl) {
  std::ostringstream s;
  const std::string first = "self.submap" + std::to_string(with_vl[0]);
  s << "def vl_features(self, points: Tensor) -> Tensor:\n"
    << "    assert points.dim() == 2 and points.size(1) == 3, \"HigsSdfFusedMap: points must be [N,3]\"\n"
    << "    f = " << first << ".vl_features(points)\n"
    << "    taken = " << first << ".vl_observed(points)\n";
  for (size_t k = 1; k < with_vl.size(); ++k) {
    const std::string sub = "self.submap" + std::to_string(with_vl[k]);
    s << "    o = " << sub << ".vl_observed(points)\n"
      << "    f = torch.where((o & torch.logical_not(taken)).unsqueeze(1), " << sub << ".vl_features(points), f)\n"
      << "    taken = taken | o\n";
  }
  s << "    return f\n\n"
    << "def vl_observed(self, points: Tensor) -> Tensor:\n"
    << "    return " << first << ".vl_observed(points)";
  for (size_t k = 1; k < with_vl.size(); ++k) s << " | self.submap" << with_vl[k] << ".vl_observed(points)";
  s << "\n";
  return s.str();
}

// A map of several submaps: one submodule per submap and the averaging of
// Submap Fusion (models/fields/fused_sdf_field.h), unrolled into the source.
torch::jit::Module make_torchscript_fused_map(const SdfMap& map, const VlDecoder& vl_decoder) {
  torch::jit::Module m(c10::QualifiedName("__torch__.higs.HigsSdfFusedMap"));
  const size_t S = map.submaps.size();
  std::vector<size_t> with_vl;
  for (size_t i = 0; i < S; ++i) {
    SdfField field = map.submaps[i].field;
    torch::jit::Module sub(c10::QualifiedName("__torch__.higs.HigsSdfSubmap" + std::to_string(i)));
    add_submap_members(sub, field);
    add_submap_masks(sub, map.submaps[i].observed, field->grid()->level_features(0).scalar_type());
    if (vl_decoder && map.submaps[i].vl) {
      add_vl_members(sub, map.submaps[i].vl);
      with_vl.push_back(i);
    }
    m.register_module("submap" + std::to_string(i), sub);
  }
  SdfField first = map.submaps[0].field;
  m.register_module("decoder", make_torchscript_decoder(first->decoder()));
  m.register_attribute("info", c10::StringType::get(), c10::IValue(map.info.dump()));
  m.register_attribute("num_submaps", c10::IntType::get(), c10::IValue(int64_t(S)));
  std::ostringstream s;
  s << "def features(self, points: Tensor) -> Tensor:\n"
    << "    assert points.dim() == 2 and points.size(1) == 3, \"HigsSdfFusedMap: points must be [N,3]\"\n";
  for (size_t i = 0; i < S; ++i) {
    s << "    f" << i << " = self.submap" << i << ".features(points)\n"
      << "    b" << i << " = self.submap" << i << ".inside(points)\n"
      << "    o" << i << " = self.submap" << i << ".observed(points)\n";
  }
  s << "    any = o0";
  for (size_t i = 1; i < S; ++i) s << " | o" << i;
  s << "\n";
  for (size_t i = 0; i < S; ++i) {
    s << "    w" << i << " = torch.where(any, o" << i << ", b" << i << ").to(f" << i << ".dtype).unsqueeze(1)\n";
  }
  s << "    num = f0 * w0";
  for (size_t i = 1; i < S; ++i) s << " + f" << i << " * w" << i;
  s << "\n    den = w0";
  for (size_t i = 1; i < S; ++i) s << " + w" << i;
  s << "\n    return num / den.clamp_min(1.0)\n";
  m.define(s.str());
  std::ostringstream obs;
  obs << "def observed(self, points: Tensor) -> Tensor:\n    return self.submap0.observed(points)";
  for (size_t i = 1; i < S; ++i) obs << " | self.submap" << i << ".observed(points)";
  obs << "\n\ndef inside(self, points: Tensor) -> Tensor:\n    return self.submap0.inside(points)";
  for (size_t i = 1; i < S; ++i) obs << " | self.submap" << i << ".inside(points)";
  obs << "\n";
  m.define(obs.str());
  m.define(kForwardSource);
  if (vl_decoder) m.define(fused_vl_source(with_vl));
  add_vl_head(m, vl_decoder);
  return m;
}

}  // namespace

torch::jit::Module make_torchscript_decoder(SdfDecoder& decoder) {
  torch::jit::Module m(c10::QualifiedName("__torch__.higs.HigsSdfDecoder"));
  std::vector<std::pair<torch::Tensor, torch::Tensor>> layers;
  for (const auto& l : decoder->layers()) layers.emplace_back(l->weight, l->bias);
  add_linear_parameters(m, layers);
  m.register_attribute("config", c10::StringType::get(),
                       c10::IValue(decoder->config().to_json().dump()));
  m.define(decoder_source(*decoder));
  return m;
}

torch::jit::Module make_torchscript_vl_decoder(VlDecoder& decoder) {
  torch::jit::Module m(c10::QualifiedName("__torch__.higs.HigsVlDecoder"));
  const VlDecoderConfig& c = decoder->config();
  const auto params = decoder->named_parameters(true);
  std::vector<std::pair<torch::Tensor, torch::Tensor>> layers;
  for (size_t i = 0; i <= c.hidden_dims.size(); ++i) {
    const std::string p = "linear" + std::to_string(i);
    layers.emplace_back(params[p + ".weight"], params[p + ".bias"]);
  }
  add_linear_parameters(m, layers);
  std::string ret = "x";
  if (c.linear_skip) {  // vl_decoder.h: + S features
    m.register_parameter("skip_weight", frozen_copy(params["skip.weight"]), false);
    ret = "x + torch.mm(features, self.skip_weight.t())";
  }
  m.register_attribute("config", c10::StringType::get(), c10::IValue(c.to_json().dump()));
  m.define(mlp_source("HigsVlDecoder", c.input_dim, layers.size(), "    x = torch.relu(x)\n", ret));
  return m;
}

torch::jit::Module make_torchscript_map(const SdfMap& map, VlDecoder vl_decoder, bool allow_other_vl_decoder) {
  if (map.empty()) throw Error("make_torchscript_map: the map has no SDF field");
  check_vl_decoder(map, vl_decoder, allow_other_vl_decoder);
  if (map.num_submaps() > 1) return make_torchscript_fused_map(map, vl_decoder);
  SdfField field = map.submaps[0].field;  // the holder's non-const accessors; same module
  torch::jit::Module m(c10::QualifiedName("__torch__.higs.HigsSdfMap"));
  add_submap_members(m, field);
  add_submap_masks(m, map.submaps[0].observed, field->grid()->level_features(0).scalar_type());
  m.register_module("decoder", make_torchscript_decoder(field->decoder()));
  m.register_attribute("info", c10::StringType::get(), c10::IValue(map.info.dump()));
  m.define(kForwardSource);
  if (vl_decoder) add_vl_members(m, map.submaps[0].vl);
  add_vl_head(m, vl_decoder);
  return m;
}

void export_sdf_decoder(SdfDecoder& decoder, const std::string& path) {
  save_module(make_torchscript_decoder(decoder), path);
}

void export_vl_decoder(VlDecoder& decoder, const std::string& path) {
  save_module(make_torchscript_vl_decoder(decoder), path);
}

void export_sdf_map(const SdfMap& map, const std::string& path, VlDecoder vl_decoder,
                    bool allow_other_vl_decoder) {
  save_module(make_torchscript_map(map, std::move(vl_decoder), allow_other_vl_decoder), path);
}

}  // namespace higs
