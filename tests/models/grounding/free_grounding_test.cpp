// Training-free grounding on a hand-made featurised cloud: the connected
// components against a brute-force flood fill, IoU, pooling, and the best box
// around the points that match the text.
#include "models/grounding/free_grounding.h"

#include <gtest/gtest.h>

#include <set>

namespace higs {
namespace {

TEST(FreeGrounding, ComponentsMatchAFloodFillOverNeighbouringCells) {
  torch::manual_seed(0);
  const auto pts = (torch::rand({200, 3}) * 2.0).contiguous();
  const auto comp = cell_components(pts, 0.1);
  const auto ijk = (pts / 0.1).floor().to(torch::kInt64);
  // Brute force: two points are linked when their cells touch (Chebyshev <= 1).
  const int64_t n = pts.size(0);
  std::vector<int64_t> label(size_t(n), -1);
  int64_t next = 0;
  for (int64_t s = 0; s < n; ++s) {
    if (label[size_t(s)] >= 0) continue;
    std::vector<int64_t> stack{s};
    label[size_t(s)] = next;
    while (!stack.empty()) {
      const int64_t i = stack.back();
      stack.pop_back();
      for (int64_t j = 0; j < n; ++j) {
        if (label[size_t(j)] < 0 && (ijk[i] - ijk[j]).abs().max().item<int64_t>() <= 1) {
          label[size_t(j)] = next;
          stack.push_back(j);
        }
      }
    }
    ++next;
  }
  EXPECT_EQ(comp.max().item<int64_t>() + 1, next);
  // Same partition: pairs agree.
  for (int64_t i = 0; i < n; i += 7) {
    for (int64_t j = 0; j < n; j += 3) {
      EXPECT_EQ(comp[i].item<int64_t>() == comp[j].item<int64_t>(), label[size_t(i)] == label[size_t(j)]);
    }
  }
}

TEST(FreeGrounding, BoxIouAndPooling) {
  const Eigen::Vector3d z = Eigen::Vector3d::Zero(), o = Eigen::Vector3d::Ones();
  EXPECT_DOUBLE_EQ(box_iou(z, o, z, o), 1.0);
  EXPECT_NEAR(box_iou(z, o, Eigen::Vector3d(0.5, 0, 0), Eigen::Vector3d(1.5, 1, 1)), 1.0 / 3.0, 1e-12);
  EXPECT_EQ(box_iou(z, o, Eigen::Vector3d(2, 2, 2), Eigen::Vector3d(3, 3, 3)), 0.0);
  const auto p = torch::tensor({{0.01f, 0.01f, 0.01f}, {0.03f, 0.01f, 0.01f}, {0.5f, 0.5f, 0.5f}});
  const auto f = torch::tensor({{1.0f, 0.0f}, {0.0f, 1.0f}, {1.0f, 0.0f}});
  auto [dp, df] = voxel_downsample_features(p, f, 0.05);
  ASSERT_EQ(dp.size(0), 2);
  EXPECT_NEAR(dp[0][0].item<double>(), 0.02, 1e-6);
  EXPECT_NEAR(df[0][0].item<double>(), std::sqrt(0.5), 1e-6);
}

TEST(FreeGrounding, TheBestBoxSurroundsThePointsThatMatchTheText) {
  // Two objects: "red" feature e0 in [1,1.3]^3, "blue" e1 in [3,3.4]^3, plus a floor.
  auto grid_points = [](double lo, double hi, double step) {
    std::vector<float> v;
    for (double x = lo; x <= hi + 1e-9; x += step)
      for (double y = lo; y <= hi + 1e-9; y += step)
        for (double z = lo; z <= hi + 1e-9; z += step) v.insert(v.end(), {float(x), float(y), float(z)});
    return torch::tensor(v).reshape({-1, 3});
  };
  const auto red = grid_points(1.0, 1.3, 0.05), blue = grid_points(3.0, 3.4, 0.05);
  const auto floor = torch::rand({500, 3}) * torch::tensor({5.0f, 5.0f, 0.0f});
  const auto pts = torch::cat({red, blue, floor});
  auto feats = torch::zeros({pts.size(0), 3});
  feats.slice(0, 0, red.size(0)).select(1, 0).fill_(1);
  feats.slice(0, red.size(0), red.size(0) + blue.size(0)).select(1, 1).fill_(1);
  feats.slice(0, red.size(0) + blue.size(0)).select(1, 2).fill_(1);
  feats += 0.05 * torch::randn(feats.sizes());
  FreeGroundingConfig c;
  const auto r = ground_free(pts, feats, torch::tensor({0.9f, 0.1f, 0.0f}), c);
  ASSERT_FALSE(r.boxes.empty());
  EXPECT_EQ(r.scores.size(0), pts.size(0));
  const auto& b = r.boxes[0];
  EXPECT_GT(box_iou(b.min, b.max, Eigen::Vector3d::Constant(1.0), Eigen::Vector3d::Constant(1.3)), 0.8);
  const auto rb = ground_free(pts, feats, torch::tensor({0.0f, 1.0f, 0.0f}), c);
  EXPECT_GT(box_iou(rb.boxes[0].min, rb.boxes[0].max, Eigen::Vector3d::Constant(3.0), Eigen::Vector3d::Constant(3.4)),
            0.8);
  EXPECT_THROW(ground_free(pts, feats, torch::zeros({4}), c), std::exception);
}

}  // namespace
}  // namespace higs
