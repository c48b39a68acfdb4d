#include "train/grounding/grounding_eval.h"

#include <algorithm>

#include "core/base/clock.h"
#include "core/base/error.h"
#include "models/grounding/free_grounding.h"

namespace higs {

namespace {

double ge_iou(const torch::Tensor& box6, const ObjectBox& gt) {
  const auto [lo, hi] = box_corners(box6, "evaluate_grounding");
  return box_iou(lo, hi, gt.min, gt.max);
}

}  // namespace

std::vector<int> objects_named_like_target(const GroundingRoom& room, size_t utterance) {
  const synth::Utterance& u = room.utterances.at(utterance);
  const synth::NounPhrase& name = room.queries.at(utterance).target;
  std::vector<int> out;
  for (const auto& [id, o] : room.objects) {
    const bool anchor = std::find(u.anchor_ids.begin(), u.anchor_ids.end(), id) != u.anchor_ids.end();
    if (!anchor && o.category == name.category && (name.color.empty() || o.color == name.color)) out.push_back(id);
  }
  return out;
}

Json GroundingOutcomes::to_json() const {
  return {{"named", named.to_json()}, {"on_anchor", anchor_rate()}, {"chance", chance()}};
}

double record_answer(GroundingEvaluation& e, const GroundingRoom& room, size_t utterance, const Eigen::Vector3d& min,
                     const Eigen::Vector3d& max) {
  const synth::Utterance& u = room.utterances.at(utterance);
  const ObjectBox& gt = room.objects.at(u.target_id);
  const double iou = box_iou(min, max, gt.min, gt.max);
  e.all.add(iou);
  e.by_relation[u.relation].add(iou);
  e.answer_iou.push_back(iou);
  const std::vector<int> named = objects_named_like_target(room, utterance);
  double best = iou;
  for (int id : named) best = std::max(best, box_iou(min, max, room.objects.at(id).min, room.objects.at(id).max));
  GroundingOutcomes& o = e.outcomes;
  o.named.add(best);
  bool anchor = false;
  for (int id : u.anchor_ids) {
    const auto it = room.objects.find(id);
    anchor |= it != room.objects.end() && box_iou(min, max, it->second.min, it->second.max) >= 0.25;
  }
  o.on_anchor += anchor;
  o.chance_sum += 1.0 / double(std::max<size_t>(1, named.size()));
  ++o.n;
  return iou;
}

Json GroundingEvaluation::to_json() const {
  Json j = {{"all", all.to_json()},
            {"ms_per_query", ms_per_query},
            {"head_box", head_box.to_json()},
            {"lattice_box", lattice_box.to_json()},
            {"surface_box", surface_box.to_json()},
            {"oracle", oracle.to_json()},
            {"outcomes", outcomes.to_json()},
            {"on_target", on_target_rate()}};
  for (const auto& [r, t] : by_relation) j["by_relation"][r] = t.to_json();
  return j;
}

GroundingEvaluation evaluate_grounding(GroundingNet& net, const std::vector<GroundingRoom>& rooms, int batch,
                                       VlDecoder vl_decoder, const PriorBoxes* prior,
                                       const SimilarityPriorConfig& prior_config) {
  if (prior && prior->size() != rooms.size()) throw Error("evaluate_grounding: prior boxes for another set of rooms");
  torch::NoGradGuard no_grad;
  const bool was_training = net->is_training();
  net->eval();
  GroundingEvaluation out;
  double total_s = 0, diagnostics_s = 0;
  for (size_t r = 0; r < rooms.size(); ++r) {
    const GroundingRoom& room = rooms[r];
    if (prior && (*prior)[r].size() != room.utterances.size()) {
      throw Error("evaluate_grounding: prior boxes of room " + std::to_string(room.seed) + " for another utterance list");
    }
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
        // Every proposal, best first, with its answer box: the fused choice
        // needs them, the oracle diagnostic too (computed once for both).
        std::vector<GroundingAnswer> ranked;
        std::vector<torch::Tensor> ranked_boxes;
        const auto rank_all = [&] {
          if (!ranked.empty()) return;
          ranked = ranked_proposals(last, tokens, b, int(last.boxes.size(1)), /*nms_iou=*/2.0);
          for (const GroundingAnswer& p : ranked) ranked_boxes.push_back(net->answer_box(p, input));
        };
        GroundingAnswer a;
        std::pair<Eigen::Vector3d, Eigen::Vector3d> answer;
        if (prior) {
          rank_all();
          const std::vector<GroundedBox>& candidates = (*prior)[r][k];
          const PriorChoice chosen = choose_with_similarity_prior(ranked_boxes, candidates, prior_config);
          a = ranked[chosen.proposal];
          answer = chosen.prior < 0 ? box_corners(ranked_boxes[chosen.proposal], "evaluate_grounding")
                                    : std::pair{candidates[size_t(chosen.prior)].min, candidates[size_t(chosen.prior)].max};
        } else {
          a = best_proposal(last, tokens, b);
          answer = box_corners(net->answer_box(a, input), "evaluate_grounding");
        }
        const int target = room.utterances[k].target_id;
        const ObjectBox& gt = room.objects.at(target);
        record_answer(out, room, k, answer.first, answer.second);
        const auto d0 = Clock::now();  // the diagnostics are not part of the time per query
        out.head_box.add(ge_iou(a.box, gt));
        out.lattice_box.add(ge_iou(mask_box(a, input, false), gt));
        out.surface_box.add(ge_iou(mask_box(a, input, true), gt));
        rank_all();
        double best = 0;
        for (const torch::Tensor& box : ranked_boxes) best = std::max(best, ge_iou(box, gt));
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
