#include "models/encoders/fpt_block.h"

#include <ATen/Parallel.h>
#include <torch/csrc/autograd/grad_mode.h>
#include <torch/nn/functional/normalization.h>

#include <unordered_map>

#include "core/base/tensor_check.h"

namespace higs {
namespace {

// 21 bits per axis: coordinates (offset by 2^20) pack into one 63-bit key.
constexpr int64_t kFptKeyHalf = int64_t{1} << 20;
constexpr int kFptMaxRadius = 3;

inline uint64_t fpt_pack_key(int64_t x, int64_t y, int64_t z) {
  return (static_cast<uint64_t>(x + kFptKeyHalf) << 42) |
         (static_cast<uint64_t>(y + kFptKeyHalf) << 21) | static_cast<uint64_t>(z + kFptKeyHalf);
}

// splitmix64 finaliser: std::hash<uint64_t> is the identity in libstdc++,
// which clusters lattice keys that differ only in z.
struct FptKeyHash {
  size_t operator()(uint64_t k) const {
    k ^= k >> 30;
    k *= 0xbf58476d1ce4e5b9ULL;
    k ^= k >> 27;
    k *= 0x94d049bb133111ebULL;
    k ^= k >> 31;
    return static_cast<size_t>(k);
  }
};

}  // namespace

torch::Tensor neighbour_sum(const torch::Tensor& values, const torch::Tensor& attn, const torch::Tensor& neighbours) {
  const int64_t n = values.size(0), h = values.size(1), c = values.size(2), k_volume = neighbours.size(1);
  TORCH_CHECK(values.dim() == 3 && attn.sizes() == torch::IntArrayRef({n, k_volume, h}) && neighbours.size(0) == n,
              "neighbour_sum: values [N,H,C], attn [N,K,H], neighbours [N,K], got ", values.sizes(), ", ",
              attn.sizes(), ", ", neighbours.sizes());
  const bool needs_grad = torch::GradMode::is_enabled() && (values.requires_grad() || attn.requires_grad());
  if (needs_grad || !values.device().is_cpu()) {
    const torch::Tensor rows = neighbours.clamp_min(0).t().contiguous();  // [K,N]
    const torch::Tensor valid = neighbours.ge(0).to(values.scalar_type()).unsqueeze(-1);
    const torch::Tensor a = attn * valid;
    // One gather per offset (not per vertex) keeps the working set at [N,H,C].
    torch::Tensor sum = torch::zeros({n, h, c}, values.options());
    for (int64_t k = 0; k < k_volume; ++k) {
      sum = sum + values.index_select(0, rows[k]) * a.select(1, k).unsqueeze(-1);
    }
    return sum;
  }
  // Inference: one raw pass, no [N,H,C] temporaries per offset.
  const auto vc = values.contiguous(), ac = attn.contiguous(), nc = neighbours.contiguous();
  auto sum = torch::zeros({n, h, c}, values.options());
  AT_DISPATCH_FLOATING_TYPES(values.scalar_type(), "neighbour_sum", [&] {
    const scalar_t* vp = vc.data_ptr<scalar_t>();
    const scalar_t* ap = ac.data_ptr<scalar_t>();
    const int64_t* np = nc.data_ptr<int64_t>();
    scalar_t* out = sum.data_ptr<scalar_t>();
    at::parallel_for(0, n, 256, [&](int64_t begin, int64_t end) {
      for (int64_t i = begin; i < end; ++i) {
        scalar_t* oi = out + i * h * c;
        for (int64_t k = 0; k < k_volume; ++k) {
          const int64_t j = np[i * k_volume + k];
          if (j < 0) continue;
          const scalar_t* vj = vp + j * h * c;
          const scalar_t* aik = ap + (i * k_volume + k) * h;
          for (int64_t hh = 0; hh < h; ++hh) {
            const scalar_t w = aik[hh];
            for (int64_t cc = 0; cc < c; ++cc) oi[hh * c + cc] += w * vj[hh * c + cc];
          }
        }
      }
    });
  });
  return sum;
}

torch::Tensor hash_neighbours(const torch::Tensor& vertex_ijk, int radius) {
  check_tensor(vertex_ijk, "hash_neighbours: vertex_ijk", {-1, 3}, torch::kInt64);
  TORCH_CHECK(radius >= 0 && radius <= kFptMaxRadius, "hash_neighbours: radius must be in [0, ",
              kFptMaxRadius, "], got ", radius);
  const torch::Tensor ijk = vertex_ijk.to(torch::kCPU).contiguous();
  const int64_t n = ijk.size(0), side = 2 * radius + 1, k_volume = side * side * side;
  torch::Tensor out = torch::full({n, k_volume}, -1, torch::dtype(torch::kInt64));
  if (n == 0) return out.to(vertex_ijk.device());

  const int64_t* c = ijk.data_ptr<int64_t>();
  const int64_t lo = -kFptKeyHalf + radius, hi = kFptKeyHalf - radius;
  std::unordered_map<uint64_t, int64_t, FptKeyHash> rows;
  rows.reserve(static_cast<size_t>(2 * n));
  for (int64_t i = 0; i < n; ++i) {
    const int64_t x = c[3 * i], y = c[3 * i + 1], z = c[3 * i + 2];
    TORCH_CHECK(x >= lo && x < hi && y >= lo && y < hi && z >= lo && z < hi,
                "hash_neighbours: vertex ", i, " (", x, ",", y, ",", z, ") outside [", lo, ", ", hi,
                ")");
    TORCH_CHECK(rows.emplace(fpt_pack_key(x, y, z), i).second, "hash_neighbours: vertex ", i, " (",
                x, ",", y, ",", z, ") appears twice");
  }
  int64_t* o = out.data_ptr<int64_t>();
  // Read-only lookups: safe to run in parallel.
  at::parallel_for(0, n, 1024, [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i) {
      int64_t* row = o + i * k_volume;
      for (int64_t dx = -radius; dx <= radius; ++dx) {
        for (int64_t dy = -radius; dy <= radius; ++dy) {
          for (int64_t dz = -radius; dz <= radius; ++dz, ++row) {
            const auto it = rows.find(fpt_pack_key(c[3 * i] + dx, c[3 * i + 1] + dy, c[3 * i + 2] + dz));
            if (it != rows.end()) *row = it->second;
          }
        }
      }
    }
  });
  return out.to(vertex_ijk.device());
}

FptBlockConfig FptBlockConfig::from_json(const Json& j, const std::string& path) {
  FptBlockConfig c;
  ConfigReader r(j, path);
  r.get("channels", c.channels);
  r.get("heads", c.heads);
  r.get("radius", c.radius);
  r.get("sdf_guided", c.sdf_guided);
  r.finish();
  c.validate(path);
  return c;
}

Json FptBlockConfig::to_json() const {
  Json j = {{"channels", channels}, {"heads", heads}, {"radius", radius}};
  // Written only when set, so the files of plain blocks keep their config.
  if (sdf_guided) j["sdf_guided"] = true;
  return j;
}

void FptBlockConfig::validate(const std::string& path) const {
  config_require(channels > 0, config_key_path(path, "channels"), "must be > 0", channels);
  config_require(heads > 0, config_key_path(path, "heads"), "must be > 0", heads);
  config_require(channels % heads == 0, config_key_path(path, "heads"),
                 "must divide channels (" + std::to_string(channels) + ")", heads);
  config_require(radius >= 0 && radius <= kFptMaxRadius, config_key_path(path, "radius"),
                 "must be in [0, " + std::to_string(kFptMaxRadius) + "]", radius);
}

LightweightSelfAttentionImpl::LightweightSelfAttentionImpl(int channels, int heads, int radius, bool sdf_guided)
    : channels_(channels),
      heads_(heads),
      kernel_volume_((2 * radius + 1) * (2 * radius + 1) * (2 * radius + 1)) {
  // delta_abs: FPT's intra_pos_mlp (3 -> C -> C here, ReLU between).
  pos_hidden_ = register_module("pos_hidden", torch::nn::Linear(3, channels));
  pos_out_ = register_module("pos_out", torch::nn::Linear(channels, channels));
  if (sdf_guided) {
    sdf_hidden_ = register_module("sdf_hidden", torch::nn::Linear(3, channels));
    sdf_out_ = register_module("sdf_out", torch::nn::Linear(channels, channels));
  }
  query_ = register_module("query", torch::nn::Linear(channels, channels));
  value_ = register_module("value", torch::nn::Linear(channels, channels));
  out_ = register_module("out", torch::nn::Linear(channels, channels));
  // FPT's inter_pos_enc, initialised N(0, 1) as there.
  rel_pos_ = register_parameter("rel_pos", torch::randn({kernel_volume_, channels}));
}

torch::Tensor LightweightSelfAttentionImpl::forward(const torch::Tensor& features,
                                                    const torch::Tensor& centroid_offset,
                                                    const torch::Tensor& neighbours,
                                                    const torch::Tensor& surface_offset) {
  namespace F = torch::nn::functional;
  const int64_t n = features.size(0), h = heads_, c = channels_ / heads_;
  // Centroid-aware voxel feature g_i (FPT Eq. 6; HIGS Eq. fpt_original_feature),
  // plus delta_sdf when SDF-guided (HIGS Eq. fpt_new_feature).
  torch::Tensor g = features + pos_out_->forward(torch::relu(pos_hidden_->forward(centroid_offset)));
  if (sdf_out_) g = g + sdf_out_->forward(torch::relu(sdf_hidden_->forward(surface_offset)));
  const auto unit = F::NormalizeFuncOptions().p(2).dim(-1);
  const torch::Tensor q = F::normalize(query_->forward(g).view({n, h, c}), unit);
  const torch::Tensor v = value_->forward(g).view({n, h, c});
  const torch::Tensor p = F::normalize(rel_pos_.view({kernel_volume_, h, c}), unit);
  // a[i,k,h] = cos(q_i^h, P_k^h), zero where offset k has no vertex (FPT's
  // kernel map simply has no entry there).
  const torch::Tensor attn = torch::einsum("nhc,khc->nkh", {q, p});
  return out_->forward(neighbour_sum(v, attn, neighbours).view({n, channels_}));
}

FptBlockImpl::FptBlockImpl(FptBlockConfig config) : config_(std::move(config)) {
  config_.validate("fpt_block");
  const int c = config_.channels;
  attn1_ = register_module("attn1", LightweightSelfAttention(c, config_.heads, config_.radius, config_.sdf_guided));
  norm1_ = register_module("norm1", torch::nn::BatchNorm1d(c));
  attn2_ = register_module("attn2", LightweightSelfAttention(c, config_.heads, config_.radius, config_.sdf_guided));
  norm2_ = register_module("norm2", torch::nn::BatchNorm1d(c));
}

torch::Tensor FptBlockImpl::forward(const torch::Tensor& features, const torch::Tensor& centroid_offset,
                                    const torch::Tensor& neighbours, const torch::Tensor& surface_offset) {
  const int64_t side = 2 * config_.radius + 1;
  check_tensor(features, "FptBlock: features", {-1, config_.channels}, norm1_->weight.scalar_type());
  const int64_t n = features.size(0);
  check_tensor(centroid_offset, "FptBlock: centroid_offset", {n, 3}, features.scalar_type());
  check_tensor(neighbours, "FptBlock: neighbours", {n, side * side * side}, torch::kInt64);
  if (config_.sdf_guided) {
    check_tensor(surface_offset, "FptBlock: surface_offset", {n, 3}, features.scalar_type());
  } else {
    TORCH_CHECK(!surface_offset.defined(), "FptBlock: surface_offset given to a block without sdf_guided");
  }
  if (n == 0) return torch::zeros_like(features);
  // FPT ResidualBlockWithPointsBase: both layers see the same centroid offsets.
  torch::Tensor x =
      torch::relu(norm1_->forward(attn1_->forward(features, centroid_offset, neighbours, surface_offset)));
  x = norm2_->forward(attn2_->forward(x, centroid_offset, neighbours, surface_offset));
  return torch::relu(x + features);
}

}  // namespace higs
