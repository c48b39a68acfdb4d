#include "models/grounding/candidate_comparison.h"

#include <vector>

namespace higs {

int64_t comparison_width(int64_t channels) {
  return 3 * (2 * channels + channels * (channels - 1) / 2) + 1;
}

torch::Tensor candidate_comparison(const torch::Tensor& look, const torch::Tensor& offset,
                                   const torch::Tensor& distance) {
  TORCH_CHECK(look.dim() == 2 && offset.dim() == 4 && offset.size(3) == 3 && distance.dim() == 3,
              "candidate_comparison: look [B,M], offset [B,M,K,3], distance [B,M,K]");
  const int64_t b = look.size(0), m = look.size(1), k = distance.size(2);
  TORCH_CHECK(offset.size(0) == b && offset.size(1) == m && offset.size(2) == k && distance.size(0) == b &&
                  distance.size(1) == m,
              "candidate_comparison: sizes differ: look ", look.sizes(), ", offset ", offset.sizes(), ", distance ",
              distance.sizes());
  std::vector<torch::Tensor> quantities{distance, offset.norm(2, -1)};
  for (int64_t i = 0; i < k; ++i) {
    for (int64_t j = i + 1; j < k; ++j) {
      quantities.push_back((0.5 * (offset.select(2, i) + offset.select(2, j))).norm(2, -1).unsqueeze(-1));
    }
  }
  const torch::Tensor q = torch::cat(quantities, 2);                      // [B,M,Q]
  const torch::Tensor log_a = torch::log_softmax(look, 1).unsqueeze(-1);  // [B,M,1]
  const torch::Tensor a = log_a.exp();
  const double tau = kCandidateTemperature;
  const torch::Tensor mean = (a * q).sum(1, true);
  const torch::Tensor softmin = -tau * torch::logsumexp(log_a - q / tau, 1, true);
  const torch::Tensor softmax = tau * torch::logsumexp(log_a + q / tau, 1, true);
  const torch::Tensor gaps = 5.0 * torch::cat({q - mean, q - softmin, softmax - q}, 2);
  const torch::Tensor relative_look = ((look - std::get<0>(look.max(1, true))) / 10.0).clamp_min(-2.0).unsqueeze(-1);
  return torch::cat({gaps, relative_look}, 2);
}

}  // namespace higs
