#include "train/grounding/grounding_eval.h"

#include <algorithm>

#include "core/base/clock.h"
#include "models/grounding/free_grounding.h"

namespace higs {

namespace {

double ge_iou(const torch::Tensor& box6, const ObjectBox& gt) {
  const auto box = box6.to(torch::kFloat64).contiguous();
  const double* b = box.data_ptr<double>();
  return box_iou(Eigen::Vector3d(b[0], b[1], b[2]), Eigen::Vector3d(b[3], b[4], b[5]), gt.min, gt.max);
}

// xyzxyz of the vertices whose probability exceeds 0.5 (the head's box when
// none does): a network with SDF features takes their surface projections
// (GroundingScene::surface), a cloud its voxels' mean points; a map's
// lattice vertices without SDF are grown by half a cell.
torch::Tensor ge_mask_box(const GroundingAnswer& a, const GroundingScene& scene, bool use_sdf) {
  const torch::Tensor on = a.vertex_probability.gt(0.5).nonzero().squeeze(1);
  if (on.numel() == 0) return a.box;
  const bool surface = use_sdf && scene.surface.defined();
  const torch::Tensor& points = surface ? scene.surface : scene.coords;
  const torch::Tensor c = points.index_select(0, on.to(points.device()));
  const float h = (surface || !scene.sdf.defined()) ? 0.0f : float(0.5 * scene.voxel_m);
  return torch::cat({std::get<0>(c.min(0)) - h, std::get<0>(c.max(0)) + h}).cpu();
}

}  // namespace

Json GroundingEvaluation::to_json() const {
  Json j = {{"all", all.to_json()},
            {"ms_per_query", ms_per_query},
            {"mask_box", mask_box.to_json()},
            {"oracle", oracle.to_json()},
            {"on_target", on_target_rate()}};
  for (const auto& [r, t] : by_relation) j["by_relation"][r] = t.to_json();
  return j;
}

GroundingEvaluation evaluate_grounding(GroundingNet& net, const std::vector<GroundingRoom>& rooms, int batch,
                                       VlDecoder vl_decoder) {
  torch::NoGradGuard no_grad;
  const bool was_training = net->is_training();
  net->eval();
  GroundingEvaluation out;
  double total_s = 0, diagnostics_s = 0;
  for (const GroundingRoom& room : rooms) {
    const auto t0 = Clock::now();
    torch::Tensor kept;
    const GroundingScene input = net->input_scene(room.scene, &kept, vl_decoder);
    const torch::Tensor encoded = net->encode_scene(input);
    for (size_t start = 0; start < room.utterances.size(); start += size_t(batch)) {
      const size_t end = std::min(room.utterances.size(), start + size_t(batch));
      std::vector<std::string> texts;
      for (size_t k = start; k < end; ++k) texts.push_back(room.utterances[k].text);
      const TokenBatch tokens = net->tokenize(texts);
      const GroundingPrediction last = net->decode(input, encoded, tokens).back();
      for (size_t k = start; k < end; ++k) {
        const int64_t b = int64_t(k - start);
        const GroundingAnswer a = best_proposal(last, tokens, b);
        const int target = room.utterances[k].target_id;
        const ObjectBox& gt = room.objects.at(target);
        const double iou = ge_iou(a.box, gt);
        out.all.add(iou);
        out.by_relation[room.utterances[k].relation].add(iou);
        const auto d0 = Clock::now();  // the diagnostics are not part of the time per query
        out.mask_box.add(ge_iou(ge_mask_box(a, input, net->config().use_sdf), gt));
        double best = 0;
        for (int64_t m = 0; m < last.boxes.size(1); ++m) best = std::max(best, ge_iou(last.boxes[b][m], gt));
        out.oracle.add(best);
        const auto mask = room.vertex_masks.find(target);
        if (mask != room.vertex_masks.end()) {
          const int64_t peak = kept[a.vertex_probability.argmax().item<int64_t>()].item<int64_t>();
          out.on_target += mask->second[peak].item<float>() > 0.5f;
        }
        diagnostics_s += seconds_since(d0);
      }
    }
    total_s += seconds_since(t0);
  }
  out.ms_per_query = out.all.n ? 1000.0 * (total_s - diagnostics_s) / out.all.n : 0.0;
  if (was_training) net->train();
  return out;
}

}  // namespace higs
