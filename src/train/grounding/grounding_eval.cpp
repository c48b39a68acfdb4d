#include "train/grounding/grounding_eval.h"

#include <algorithm>

#include "core/base/clock.h"
#include "models/grounding/free_grounding.h"

namespace higs {

Json GroundingEvaluation::to_json() const {
  Json j = {{"all", all.to_json()}, {"ms_per_query", ms_per_query}};
  for (const auto& [r, t] : by_relation) j["by_relation"][r] = t.to_json();
  return j;
}

GroundingEvaluation evaluate_grounding(GroundingNet& net, const std::vector<GroundingRoom>& rooms, int batch,
                                       VlDecoder vl_decoder) {
  torch::NoGradGuard no_grad;
  const bool was_training = net->is_training();
  net->eval();
  GroundingEvaluation out;
  double total_s = 0;
  for (const GroundingRoom& room : rooms) {
    const auto t0 = Clock::now();
    const GroundingScene input = net->input_scene(room.scene, nullptr, vl_decoder);
    const torch::Tensor encoded = net->encode_scene(input);
    for (size_t start = 0; start < room.utterances.size(); start += size_t(batch)) {
      const size_t end = std::min(room.utterances.size(), start + size_t(batch));
      std::vector<std::string> texts;
      for (size_t k = start; k < end; ++k) texts.push_back(room.utterances[k].text);
      const TokenBatch tokens = net->tokenize(texts);
      const GroundingPrediction last = net->decode(input, encoded, tokens).back();
      for (size_t k = start; k < end; ++k) {
        const GroundingAnswer a = best_proposal(last, tokens, int64_t(k - start));
        const ObjectBox& gt = room.objects.at(room.utterances[k].target_id);
        const auto box = a.box.to(torch::kFloat64).contiguous();
        const double* b = box.data_ptr<double>();
        const double iou =
            box_iou(Eigen::Vector3d(b[0], b[1], b[2]), Eigen::Vector3d(b[3], b[4], b[5]), gt.min, gt.max);
        out.all.add(iou);
        out.by_relation[room.utterances[k].relation].add(iou);
      }
    }
    total_s += seconds_since(t0);
  }
  out.ms_per_query = out.all.n ? 1000.0 * total_s / out.all.n : 0.0;
  if (was_training) net->train();
  return out;
}

}  // namespace higs
