#include "models/grounding/grounding_loss.h"

#include <torch/nn/functional/loss.h>

#include <cmath>

#include "models/grounding/box_ops.h"

namespace higs {

GroundingLossConfig GroundingLossConfig::from_json(const Json& j, const std::string& path) {
  GroundingLossConfig c;
  ConfigReader r(j, path);
  r.get("match_token", c.match_token);
  r.get("match_l1", c.match_l1);
  r.get("match_giou", c.match_giou);
  r.get("token", c.token);
  r.get("l1", c.l1);
  r.get("giou", c.giou);
  r.get("mask_bce", c.mask_bce);
  r.get("mask_dice", c.mask_dice);
  r.get("selection_bce", c.selection_bce);
  r.get("selection_dice", c.selection_dice);
  r.get("focal_alpha", c.focal_alpha);
  r.get("focal_gamma", c.focal_gamma);
  r.finish();
  c.validate(path);
  return c;
}

Json GroundingLossConfig::to_json() const {
  return {{"match_token", match_token}, {"match_l1", match_l1}, {"match_giou", match_giou},
          {"token", token},             {"l1", l1},             {"giou", giou},
          {"mask_bce", mask_bce},       {"mask_dice", mask_dice}, {"selection_bce", selection_bce},
          {"selection_dice", selection_dice}, {"focal_alpha", focal_alpha}, {"focal_gamma", focal_gamma}};
}

void GroundingLossConfig::validate(const std::string& path) const {
  for (const auto& [key, value] : {std::pair<const char*, double>{"match_token", match_token},
                                   {"match_l1", match_l1},
                                   {"match_giou", match_giou},
                                   {"token", token},
                                   {"l1", l1},
                                   {"giou", giou},
                                   {"mask_bce", mask_bce},
                                   {"mask_dice", mask_dice},
                                   {"selection_bce", selection_bce},
                                   {"selection_dice", selection_dice},
                                   {"focal_gamma", focal_gamma}}) {
    config_require(std::isfinite(value) && value >= 0, config_key_path(path, key), "must be >= 0", value);
  }
  config_require(focal_alpha >= 0 && focal_alpha <= 1, config_key_path(path, "focal_alpha"), "must be in [0, 1]",
                 focal_alpha);
}

torch::Tensor sigmoid_focal_loss(const torch::Tensor& logits, const torch::Tensor& targets, double alpha,
                                 double gamma) {
  TORCH_CHECK(logits.sizes() == targets.sizes(), "sigmoid_focal_loss: logits ", logits.sizes(), " vs targets ",
              targets.sizes());
  const torch::Tensor p = torch::sigmoid(logits);
  // log p_t through the stable BCE-with-logits.
  const torch::Tensor ce = torch::binary_cross_entropy_with_logits(logits, targets, {}, {}, at::Reduction::None);
  const torch::Tensor p_t = p * targets + (1 - p) * (1 - targets);
  const torch::Tensor alpha_t = alpha * targets + (1 - alpha) * (1 - targets);
  return alpha_t * (1 - p_t).pow(gamma) * ce;
}

torch::Tensor dice_loss(const torch::Tensor& logits, const torch::Tensor& targets) {
  TORCH_CHECK(logits.dim() == 2 && logits.sizes() == targets.sizes(), "dice_loss: expected equal [K,G], got ",
              logits.sizes(), " and ", targets.sizes());
  const torch::Tensor p = torch::sigmoid(logits);
  return 1 - (2 * (p * targets).sum(1) + 1) / (p.sum(1) + targets.sum(1) + 1);
}

Assignment match_proposals(const GroundingPrediction& prediction, int64_t b, const GroundingTarget& target,
                           const torch::Tensor& text_valid, const GroundingLossConfig& config) {
  torch::NoGradGuard no_grad;
  const torch::Tensor valid = text_valid[b].to(prediction.token_logits.scalar_type());
  const torch::Tensor prob = torch::sigmoid(prediction.token_logits[b]) * valid;           // [M,L]
  const torch::Tensor words = target.token_mask.to(prob.scalar_type()) * valid;           // [K,L]
  const torch::Tensor token_cost = -prob.matmul(words.t()) / words.sum(1).clamp_min(1);  // [M,K]
  const torch::Tensor boxes = prediction.boxes[b], gt = target.boxes.to(boxes.scalar_type());
  const torch::Tensor cost = config.match_token * token_cost +
                             config.match_l1 * box_l1_pairwise(boxes, gt) / target.length_scale -
                             config.match_giou * box_giou_pairwise(boxes, gt);
  const torch::Tensor c = cost.to(torch::kCPU, torch::kFloat64).contiguous();
  const std::vector<double> values(c.data_ptr<double>(), c.data_ptr<double>() + c.numel());
  return linear_sum_assignment(values, c.size(0), c.size(1));
}

GroundingLossTerms grounding_loss(const std::vector<GroundingPrediction>& layers,
                                  const std::vector<GroundingTarget>& targets, const torch::Tensor& text_valid,
                                  const GroundingLossConfig& config) {
  TORCH_CHECK(!layers.empty(), "grounding_loss: no decoder layer");
  const int64_t batch = layers[0].token_logits.size(0), length = layers[0].token_logits.size(2);
  TORCH_CHECK(int64_t(targets.size()) == batch, "grounding_loss: ", targets.size(), " targets for a batch of ", batch);
  TORCH_CHECK(text_valid.dim() == 2 && text_valid.size(0) == batch && text_valid.size(1) == length,
              "grounding_loss: text_valid must be [", batch, ",", length, "], got ", text_valid.sizes());
  int64_t objects = 0;
  for (const auto& t : targets) {
    TORCH_CHECK(t.boxes.dim() == 2 && t.boxes.size(1) == 6, "grounding_loss: target boxes must be [K,6]");
    TORCH_CHECK(t.token_mask.dim() == 2 && t.token_mask.size(0) == t.boxes.size(0) && t.token_mask.size(1) == length,
                "grounding_loss: token_mask must be [K,", length, "], got ", t.token_mask.sizes());
    objects += t.boxes.size(0);
  }
  const double norm = double(std::max<int64_t>(objects, 1));
  GroundingLossTerms out;
  torch::Tensor total = torch::zeros({}, layers[0].token_logits.options());
  for (const GroundingPrediction& p : layers) {
    const torch::Tensor valid = text_valid.to(p.token_logits.scalar_type());
    torch::Tensor token_target = torch::zeros_like(p.token_logits);
    torch::Tensor l1 = torch::zeros({}, total.options()), giou = l1, bce = l1, dice = l1;
    for (int64_t b = 0; b < batch; ++b) {
      const GroundingTarget& t = targets[size_t(b)];
      if (t.boxes.size(0) == 0) continue;
      const Assignment a = match_proposals(p, b, t, text_valid, config);
      const torch::Tensor rows = torch::tensor(a.rows, torch::kInt64).to(p.boxes.device());
      const torch::Tensor cols = torch::tensor(a.cols, torch::kInt64).to(p.boxes.device());
      token_target[b].index_copy_(0, rows, t.token_mask.to(token_target.scalar_type()).index_select(0, cols));
      const torch::Tensor pb = p.boxes[b].index_select(0, rows);
      const torch::Tensor gb = t.boxes.to(pb.scalar_type()).index_select(0, cols);
      l1 = l1 + (pb - gb).abs().sum() / t.length_scale;
      giou = giou + (1 - box_giou_pairwise(pb, gb).diagonal()).sum();
      const torch::Tensor ml = p.mask_logits[b].index_select(0, rows);
      const torch::Tensor mt = t.vertex_mask.to(ml.scalar_type()).index_select(0, cols);
      TORCH_CHECK(mt.size(1) == ml.size(1), "grounding_loss: vertex_mask has ", mt.size(1), " vertices, logits ",
                  ml.size(1));
      bce = bce + torch::binary_cross_entropy_with_logits(ml, mt, {}, {}, at::Reduction::None).mean(1).sum();
      dice = dice + dice_loss(ml, mt).sum();
    }
    const torch::Tensor token =
        (sigmoid_focal_loss(p.token_logits, token_target, config.focal_alpha, config.focal_gamma) *
         valid.unsqueeze(1))
            .sum() /
        norm;
    l1 = l1 / norm, giou = giou / norm, bce = bce / norm, dice = dice / norm;
    total = total + config.token * token + config.l1 * l1 + config.giou * giou + config.mask_bce * bce +
            config.mask_dice * dice;
    out.token += token.item<double>();
    out.l1 += l1.item<double>();
    out.giou += giou.item<double>();
    out.mask_bce += bce.item<double>();
    out.mask_dice += dice.item<double>();
  }
  const double n_layers = double(layers.size());
  out.total = total / n_layers;
  if (const torch::Tensor& sel = layers[0].selection_logits; sel.defined()) {
    TORCH_CHECK(sel.dim() == 2 && sel.size(0) == batch, "grounding_loss: selection_logits must be [", batch,
                ",G], got ", sel.sizes());
    torch::Tensor bce = torch::zeros({}, total.options()), dice = bce;
    for (int64_t b = 0; b < batch; ++b) {
      const GroundingTarget& t = targets[size_t(b)];
      if (t.boxes.size(0) == 0) continue;
      TORCH_CHECK(t.vertex_mask.size(1) == sel.size(1), "grounding_loss: vertex_mask has ", t.vertex_mask.size(1),
                  " vertices, selection logits ", sel.size(1));
      const torch::Tensor target = std::get<0>(t.vertex_mask.to(sel.scalar_type()).max(0)).unsqueeze(0);  // [1,G]
      const torch::Tensor logits = sel[b].unsqueeze(0);
      bce = bce + torch::binary_cross_entropy_with_logits(logits, target, {}, {}, at::Reduction::Mean) *
                      double(t.boxes.size(0));
      dice = dice + dice_loss(logits, target).sum() * double(t.boxes.size(0));
    }
    bce = bce / norm, dice = dice / norm;
    out.total = out.total + config.selection_bce * bce + config.selection_dice * dice;
    out.selection_bce = bce.item<double>();
    out.selection_dice = dice.item<double>();
  }
  out.token /= n_layers, out.l1 /= n_layers, out.giou /= n_layers, out.mask_bce /= n_layers, out.mask_dice /= n_layers;
  return out;
}

}  // namespace higs
