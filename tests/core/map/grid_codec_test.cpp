#include "core/map/grid_codec.h"

#include <gtest/gtest.h>

namespace higs {
namespace {

TEST(GridCodec, CodesStayWithinHalfAStepOfEveryValue) {
  torch::manual_seed(5);
  torch::Tensor rows = torch::randn({500, 7}) * torch::tensor({1e-3f, 0.1f, 1.0f, 10.0f, 2.0f, 0.5f, 3.0f});
  rows.select(1, 4).fill_(0.25f);  // a constant column
  const QuantizedRows q = quantize_rows(rows);
  ASSERT_EQ(q.codes.sizes(), rows.sizes());
  ASSERT_EQ(q.codes.scalar_type(), torch::kUInt8);
  const torch::Tensor back = dequantize_rows(q);
  const torch::Tensor err = (back - rows).abs();
  const torch::Tensor step = q.range[1];
  // Half a step, plus float32 rounding of lo + code * step.
  const torch::Tensor bound = 0.5 * step + 1e-6 * (rows.abs().amax(0) + 1);
  EXPECT_TRUE((err <= bound.unsqueeze(0)).all().item<bool>()) << (err - bound).max();
  EXPECT_EQ(step[4].item<float>(), 0.0f);
  EXPECT_TRUE(torch::equal(back.select(1, 4), rows.select(1, 4)));
  // The column's extremes decode to themselves (codes 0 and 255).
  EXPECT_EQ(q.codes.select(1, 2).min().item<int>(), 0);
  EXPECT_EQ(q.codes.select(1, 2).max().item<int>(), 255);
  EXPECT_NEAR(back.select(1, 3).max().item<double>(), rows.select(1, 3).max().item<double>(), 1e-5);
}

TEST(GridCodec, EmptyRowsAndBadInputs) {
  const QuantizedRows q = quantize_rows(torch::zeros({0, 3}));
  EXPECT_EQ(dequantize_rows(q).sizes(), (std::vector<int64_t>{0, 3}));
  EXPECT_THROW(quantize_rows(torch::tensor({{1.0f, std::nanf("")}})), c10::Error);
  QuantizedRows bad = quantize_rows(torch::rand({4, 2}));
  bad.range.index_put_({1, 0}, -1.0f);
  EXPECT_THROW(dequantize_rows(bad), c10::Error);
  bad.range = torch::zeros({2, 3});
  EXPECT_THROW(dequantize_rows(bad), c10::Error);
}

TEST(GridCodec, OccupancyBitsRebuildTheLookupInVertexOrder) {
  torch::manual_seed(9);
  // A lookup with rows in a scattered order (as allocation appends them) and
  // a vertex count that is not a multiple of 8.
  const std::array<int64_t, 3> res = {5, 3, 7};
  const int64_t v = res[0] * res[1] * res[2];
  const torch::Tensor occupied = torch::rand({v}) < 0.4;
  const int64_t n = occupied.sum().item<int64_t>();
  torch::Tensor index = torch::full({v}, -1, torch::kInt32);
  index.masked_scatter_(occupied, torch::randperm(n, torch::kInt32));
  index = index.view({res[0], res[1], res[2]});
  const torch::Tensor features = torch::rand({n, 4});

  const torch::Tensor bits = pack_occupancy(index);
  EXPECT_EQ(bits.numel(), (v + 7) / 8);
  const torch::Tensor order = rows_in_vertex_order(index);
  ASSERT_EQ(order.numel(), n);
  const torch::Tensor rebuilt = index_from_occupancy(bits, res);
  ASSERT_EQ(rebuilt.sizes(), index.sizes());
  EXPECT_TRUE(torch::equal(rebuilt.ge(0), index.ge(0)));
  // Every vertex finds the same feature row through the rebuilt lookup.
  const torch::Tensor stored = features.index_select(0, order);
  const torch::Tensor flat_old = index.reshape({-1}), flat_new = rebuilt.reshape({-1});
  for (int64_t i = 0; i < v; ++i) {
    const int32_t a = flat_old[i].item<int32_t>(), b = flat_new[i].item<int32_t>();
    if (a < 0) continue;
    EXPECT_TRUE(torch::equal(stored[b], features[a])) << "vertex " << i;
  }
}

TEST(GridCodec, MalformedOccupancyIsRejected) {
  const std::array<int64_t, 3> res = {3, 1, 1};  // 3 vertices in one byte
  EXPECT_THROW(index_from_occupancy(torch::tensor({uint8_t(0b1000)}, torch::kUInt8), res), c10::Error);
  EXPECT_THROW(index_from_occupancy(torch::zeros({2}, torch::kUInt8), res), c10::Error);
  const torch::Tensor ok = index_from_occupancy(torch::tensor({uint8_t(0b101)}, torch::kUInt8), res);
  EXPECT_TRUE(torch::equal(ok.reshape({-1}), torch::tensor({0, -1, 1}, torch::kInt32)));
}

}  // namespace
}  // namespace higs
