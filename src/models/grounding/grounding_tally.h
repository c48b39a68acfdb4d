// Acc@25 / Acc@50 counter of grounding results (the paper's Table 2
// metric): the share of queries whose top-1 box has IoU >= 0.25 / 0.5 with
// the ground-truth box, and the mean IoU. Shared by the network's
// evaluation (train/grounding) and the grounding benches.
#pragma once
#include "core/base/config.h"

namespace higs {

struct GroundingTally {
  int n = 0, hit25 = 0, hit50 = 0;
  double iou_sum = 0;

  void add(double iou) {
    ++n;
    hit25 += iou >= 0.25;
    hit50 += iou >= 0.5;
    iou_sum += iou;
  }
  double acc25() const { return n ? double(hit25) / n : 0.0; }
  double acc50() const { return n ? double(hit50) / n : 0.0; }
  double mean_iou() const { return n ? iou_sum / n : 0.0; }
  // {"queries", "acc25", "acc50", "mean_iou"}
  Json to_json() const { return {{"queries", n}, {"acc25", acc25()}, {"acc50", acc50()}, {"mean_iou", mean_iou()}}; }
};

}  // namespace higs
