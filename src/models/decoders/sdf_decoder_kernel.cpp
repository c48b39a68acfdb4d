#include "models/decoders/sdf_decoder_kernel.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <type_traits>

#include "core/base/tensor_check.h"

// Per-point loops are inlined into an AVX2 + FMA clone of the block
// function where the CPU has them (x86-64, GCC/Clang), picked once at run
// time; other CPUs run the portable build of the same code. FMA contraction
// changes the rounding, not the maths.
#define HIGS_FORCE_INLINE inline __attribute__((always_inline))
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define HIGS_SDF_MLP_AVX2 1
#endif

namespace higs {
namespace {

constexpr int64_t kPointsPerTask = 1024;
// torch::softplus's default threshold: beta * z above it is taken as linear.
constexpr double kSoftplusThreshold = 20.0;

// The layers as raw pointers: hidden layer l has its weights transposed to
// [in, out] (the forward adds rows of it, the input gradient takes dot
// products with them); the output layer keeps its [1, in] row.
template <typename T>
struct MlpView {
  std::vector<const T*> weight_t, bias;
  std::vector<int64_t> in, out;
  const T* out_weight = nullptr;
  T out_bias = 0;
  int64_t out_in = 0;
  int64_t max_width = 0, total_hidden = 0;
  bool relu = true;
  T beta = 100;
};

// a . b with eight partial sums (a vectorisable order without -ffast-math).
template <typename T>
HIGS_FORCE_INLINE T dot8(const T* __restrict a, const T* __restrict b, int64_t n) {
  T acc[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  int64_t j = 0;
  for (; j + 8 <= n; j += 8) {
    for (int k = 0; k < 8; ++k) acc[k] += a[j + k] * b[j + k];
  }
  T s = ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]));
  for (; j < n; ++j) s += a[j] * b[j];
  return s;
}

template <typename T>
HIGS_FORCE_INLINE T hidden_activation(T z, const MlpView<T>& m) {
  if (m.relu) return z > T(0) ? z : T(0);
  const T bz = m.beta * z;
  return bz > T(kSoftplusThreshold) ? z : std::log1p(std::exp(bz)) / m.beta;
}

// d activation / dz as torch's backward computes it (ReLU: 0 at 0).
template <typename T>
HIGS_FORCE_INLINE T activation_slope(T z, const MlpView<T>& m) {
  if (m.relu) return z > T(0) ? T(1) : T(0);
  const T bz = m.beta * z;
  if (bz > T(kSoftplusThreshold)) return T(1);
  const T e = std::exp(bz);
  return e / (e + T(1));
}

// Points [begin, end), any shape and dtype: sdf[n] and, when grad is not
// null, grad[n] = dh/df_n.
template <typename T>
HIGS_FORCE_INLINE void decode_block_generic(const MlpView<T>& mlp, const T* x, int64_t din, int64_t begin,
                                            int64_t end, T* sdf, T* grad) {
  std::vector<T> z(size_t(mlp.total_hidden)), act(size_t(mlp.total_hidden));
  std::vector<T> g(size_t(std::max(mlp.max_width, din))), g_in(g.size());
  const size_t hidden = mlp.in.size();
  for (int64_t n = begin; n < end; ++n) {
    // Forward through the hidden layers, keeping the pre-activations.
    const T* a = x + n * din;
    int64_t off = 0;
    for (size_t l = 0; l < hidden; ++l) {
      T* zl = z.data() + off;
      T* al = act.data() + off;
      const int64_t out = mlp.out[l];
      std::copy(mlp.bias[l], mlp.bias[l] + out, zl);
      for (int64_t i = 0; i < mlp.in[l]; ++i) {
        const T ai = a[i];
        const T* __restrict w = mlp.weight_t[l] + i * out;
        for (int64_t j = 0; j < out; ++j) zl[j] += ai * w[j];
      }
      for (int64_t j = 0; j < out; ++j) al[j] = hidden_activation(zl[j], mlp);
      a = al;
      off += out;
    }
    sdf[n] = mlp.out_bias + dot8(a, mlp.out_weight, mlp.out_in);
    if (!grad) continue;
    // dh/df: the output row, then back through the layers.
    T* gn = grad + n * din;
    if (hidden == 0) {
      std::copy(mlp.out_weight, mlp.out_weight + din, gn);
      continue;
    }
    std::copy(mlp.out_weight, mlp.out_weight + mlp.out_in, g.begin());
    for (size_t l = hidden; l-- > 0;) {
      off -= mlp.out[l];
      const T* zl = z.data() + off;
      const int64_t out = mlp.out[l];
      for (int64_t j = 0; j < out; ++j) g[size_t(j)] *= activation_slope(zl[j], mlp);
      for (int64_t i = 0; i < mlp.in[l]; ++i) g_in[size_t(i)] = dot8(mlp.weight_t[l] + i * out, g.data(), out);
      std::copy(g_in.begin(), g_in.begin() + mlp.in[l], g.begin());
    }
    std::copy(g.begin(), g.begin() + din, gn);
  }
}

// The shipped decoder's shape in float32 (DIN inputs, one ReLU hidden layer
// of H, H a multiple of 8), sizes known at compile time and written with
// 8-lane vectors: a point's H pre-activations stay in registers through
// both passes. The generic loop runs the same arithmetic with run-time sizes
// about 4x slower (its accumulators go through memory, chain after chain).
// (Always inlined, so no vector crosses a call: -Wpsabi's ABI note does not apply.)
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
#endif
typedef float F32x8 __attribute__((vector_size(32)));

HIGS_FORCE_INLINE F32x8 load8(const float* p) {
  F32x8 v;
  std::memcpy(&v, p, sizeof(v));
  return v;
}

HIGS_FORCE_INLINE float sum8(F32x8 v) {
  return ((v[0] + v[1]) + (v[2] + v[3])) + ((v[4] + v[5]) + (v[6] + v[7]));
}

// Lane sums of eight vectors at once, [sum8(v[0]), ..., sum8(v[7])], in
// sum8's order (so bit-identical to it): pairwise adds of even and odd lanes
// (one shuffle each), three rounds, instead of eight separate reductions.
// (__builtin_shufflevector: GCC >= 12 and Clang. Vectors pass by reference:
// no vector crosses a call boundary by value.)
HIGS_FORCE_INLINE void pair_sums(const F32x8& a, const F32x8& b, F32x8& out) {
  // [a0+a1, a2+a3, b0+b1, b2+b3 | a4+a5, a6+a7, b4+b5, b6+b7]
  out = __builtin_shufflevector(a, b, 0, 2, 8, 10, 4, 6, 12, 14) +
        __builtin_shufflevector(a, b, 1, 3, 9, 11, 5, 7, 13, 15);
}

HIGS_FORCE_INLINE void sum8x8(const F32x8* v, float* out) {
  F32x8 p[4], q0, q1;
  for (int i = 0; i < 4; ++i) pair_sums(v[2 * i], v[2 * i + 1], p[i]);
  pair_sums(p[0], p[1], q0);
  pair_sums(p[2], p[3], q1);
  // q0 = [s0 s1 s2 s3 | t0 t1 t2 t3] with sum8(v[i]) = s_i + t_i; q1 likewise for v[4..7].
  const F32x8 s = __builtin_shufflevector(q0, q1, 0, 1, 2, 3, 8, 9, 10, 11) +
                  __builtin_shufflevector(q0, q1, 4, 5, 6, 7, 12, 13, 14, 15);
  std::memcpy(out, &s, sizeof(s));
}

template <int DIN, int H>
HIGS_FORCE_INLINE void decode_block_relu_f32(const MlpView<float>& mlp, const float* x, int64_t begin,
                                             int64_t end, float* sdf, float* grad) {
  static_assert(H % 8 == 0, "hidden width must be a multiple of 8");
  constexpr int NB = H / 8;
  const float* __restrict wt = mlp.weight_t[0];  // [DIN, H]
  const F32x8 zero = {0, 0, 0, 0, 0, 0, 0, 0};
  F32x8 bias[NB], out_w[NB];
  for (int b = 0; b < NB; ++b) {
    bias[b] = load8(mlp.bias[0] + 8 * b);
    out_w[b] = load8(mlp.out_weight + 8 * b);
  }
  for (int64_t n = begin; n < end; ++n) {
    const float* __restrict xn = x + n * DIN;
    F32x8 z[NB];
    for (int b = 0; b < NB; ++b) z[b] = bias[b];
    for (int i = 0; i < DIN; ++i) {
      const float xi = xn[i];
      for (int b = 0; b < NB; ++b) z[b] += xi * load8(wt + i * H + 8 * b);
    }
    F32x8 hsum = zero;
    for (int b = 0; b < NB; ++b) hsum += (z[b] > zero ? z[b] : zero) * out_w[b];
    sdf[n] = mlp.out_bias + sum8(hsum);
    if (!grad) continue;
    F32x8 g[NB];
    for (int b = 0; b < NB; ++b) g[b] = z[b] > zero ? out_w[b] : zero;
    float* gn = grad + n * DIN;
    if constexpr (DIN == 8) {
      // Eight accumulators, summed across lanes together (sum8x8).
      F32x8 acc[8];
      for (int i = 0; i < 8; ++i) {
        acc[i] = zero;
        for (int b = 0; b < NB; ++b) acc[i] += g[b] * load8(wt + i * H + 8 * b);
      }
      sum8x8(acc, gn);
    } else {
      for (int i = 0; i < DIN; ++i) {
        F32x8 acc = zero;
        for (int b = 0; b < NB; ++b) acc += g[b] * load8(wt + i * H + 8 * b);
        gn[i] = sum8(acc);
      }
    }
  }
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

template <typename T>
HIGS_FORCE_INLINE void decode_block(const MlpView<T>& mlp, const T* x, int64_t din, int64_t begin, int64_t end,
                                    T* sdf, T* grad) {
  if constexpr (std::is_same_v<T, float>) {
    if (mlp.relu && mlp.in.size() == 1 && din == 8 && mlp.out[0] == 64) {
      decode_block_relu_f32<8, 64>(mlp, x, begin, end, sdf, grad);
      return;
    }
  }
  decode_block_generic<T>(mlp, x, din, begin, end, sdf, grad);
}

template <typename T>
using DecodeBlockFn = void (*)(const MlpView<T>&, const T*, int64_t, int64_t, int64_t, T*, T*);

template <typename T>
void decode_block_portable(const MlpView<T>& mlp, const T* x, int64_t din, int64_t begin, int64_t end, T* sdf,
                           T* grad) {
  decode_block<T>(mlp, x, din, begin, end, sdf, grad);
}

#ifdef HIGS_SDF_MLP_AVX2
template <typename T>
__attribute__((target("avx2,fma"))) void decode_block_avx2(const MlpView<T>& mlp, const T* x, int64_t din,
                                                            int64_t begin, int64_t end, T* sdf, T* grad) {
  decode_block<T>(mlp, x, din, begin, end, sdf, grad);
}
#endif

template <typename T>
DecodeBlockFn<T> pick_decode_block() {
#ifdef HIGS_SDF_MLP_AVX2
  static const bool avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  if (avx2) return decode_block_avx2<T>;
#endif
  return decode_block_portable<T>;
}

}  // namespace

DecodedSdf decode_sdf_mlp(const torch::Tensor& features_in, const SdfMlpLayers& layers,
                          bool with_input_gradient) {
  TORCH_CHECK(!layers.weight.empty() && layers.weight.size() == layers.bias.size(),
              "decode_sdf_mlp: expected matching weight and bias lists");
  const int64_t din = layers.weight.front().size(1);
  check_tensor(features_in, "decode_sdf_mlp: features", {-1, din});
  TORCH_CHECK(features_in.device().is_cpu(), "decode_sdf_mlp: CPU tensors only, got ", features_in.device());
  const auto dtype = features_in.scalar_type();
  TORCH_CHECK(dtype == torch::kFloat32 || dtype == torch::kFloat64,
              "decode_sdf_mlp: features must be float32 or float64, got ", dtype);
  const torch::Tensor features = features_in.contiguous();
  const int64_t n = features.size(0);
  const size_t hidden = layers.weight.size() - 1;
  // Weights in the features' dtype; hidden layers transposed to [in, out].
  std::vector<torch::Tensor> weight_t, bias;
  for (size_t l = 0; l < hidden; ++l) {
    weight_t.push_back(layers.weight[l].detach().to(dtype).t().contiguous());
    bias.push_back(layers.bias[l].detach().to(dtype).contiguous());
  }
  const torch::Tensor out_w = layers.weight.back().detach().to(dtype).contiguous();
  const torch::Tensor out_b = layers.bias.back().detach().to(dtype).contiguous();
  TORCH_CHECK(out_w.size(0) == 1, "decode_sdf_mlp: the last layer must have one output");
  DecodedSdf out;
  out.sdf = torch::empty({n}, features.options());
  if (with_input_gradient) out.input_gradient = torch::empty({n, din}, features.options());
  AT_DISPATCH_FLOATING_TYPES(dtype, "decode_sdf_mlp", [&] {
    MlpView<scalar_t> mlp;
    for (size_t l = 0; l < hidden; ++l) {
      mlp.weight_t.push_back(weight_t[l].data_ptr<scalar_t>());
      mlp.bias.push_back(bias[l].data_ptr<scalar_t>());
      mlp.in.push_back(weight_t[l].size(0));
      mlp.out.push_back(weight_t[l].size(1));
      mlp.max_width = std::max(mlp.max_width, weight_t[l].size(1));
      mlp.total_hidden += weight_t[l].size(1);
    }
    mlp.out_weight = out_w.data_ptr<scalar_t>();
    mlp.out_bias = out_b.data_ptr<scalar_t>()[0];
    mlp.out_in = out_w.size(1);
    mlp.relu = layers.relu;
    mlp.beta = scalar_t(layers.softplus_beta);
    const scalar_t* x = features.data_ptr<scalar_t>();
    scalar_t* sdf = out.sdf.data_ptr<scalar_t>();
    scalar_t* grad = with_input_gradient ? out.input_gradient.data_ptr<scalar_t>() : nullptr;
    const DecodeBlockFn<scalar_t> run = pick_decode_block<scalar_t>();
    at::parallel_for(0, n, kPointsPerTask, [&](int64_t begin, int64_t end) {
      run(mlp, x, din, begin, end, sdf, grad);
    });
  });
  return out;
}

}  // namespace higs

#undef HIGS_FORCE_INLINE
#undef HIGS_SDF_MLP_AVX2
