// The shared SDF fitting loop: epochs, passes and steps as scheduled, and
// the cost of a one-parameter model goes down.
#include <gtest/gtest.h>

#include "slam/mapping/local_mapper.h"
#include "slam/sdf/sdf_fit.h"
#include "support/room_fixtures.h"

namespace higs {
namespace {

RayBank small_room_bank(const SdfSamplingConfig& sampling) {
  return test::synth_room_bank(5, 8, 48, 36, sampling);
}

TEST(SdfFit, PassesPerEpochCoverMinRays) {
  SdfFitSchedule s;  // 200 rays per frame, at least 20000 rays per epoch
  EXPECT_EQ(s.passes_per_epoch(100), 1);
  EXPECT_EQ(s.passes_per_epoch(150), 1);
  EXPECT_EQ(s.passes_per_epoch(4), 25);
  EXPECT_EQ(s.passes_per_epoch(3), 34);
  s.min_rays_per_epoch = 0;
  EXPECT_EQ(s.passes_per_epoch(4), 1);
}

TEST(SdfFit, RunsTheScheduledStepsAndLowersTheCost) {
  SdfFitSchedule s;
  s.epochs = 4;
  s.frames_per_batch = 3;
  s.min_rays_per_epoch = 4000;  // 8 frames x 200 rays: 3 passes of 3 batches
  const RayBank bank = small_room_bank(s.sampling);
  ASSERT_EQ(s.passes_per_epoch(bank.frames_with_rays().size(0)), 3);

  // One learnable constant SDF: the cost is lowest at a small positive value.
  auto bias = torch::zeros({1}, torch::requires_grad());
  torch::optim::Adam opt({bias}, torch::optim::AdamOptions(0.05));
  const SdfPredictor predict = [&](const torch::Tensor& p) { return bias.expand({p.size(0)}); };
  GridSpec spec = build_grid_spec(bank.surface_points(20000), GridBuilderConfig{});
  ObservedGridBuilder observed(spec, 0.1);
  SdfFitHistory h;
  MappingTimings t;
  int epochs_seen = 0;
  SdfFitHooks hooks;
  hooks.before_epoch = [&](int e) { EXPECT_EQ(e, epochs_seen++); };
  fit_sdf(bank, predict, opt, s, observed, "fit test", h, t, hooks);
  EXPECT_EQ(epochs_seen, 4);
  EXPECT_EQ(h.steps, 4 * 3 * 3);
  EXPECT_EQ(h.samples, int64_t{4} * 3 * 8 * 200 * s.sampling.samples_per_ray());
  ASSERT_EQ(h.epoch_loss.size(), 4u);
  EXPECT_LT(h.epoch_loss.back(), h.epoch_loss.front());
  for (size_t e = 0; e < 4; ++e) {
    EXPECT_NEAR(h.epoch_loss[e], h.epoch_near_surface[e] + h.epoch_free_space[e], 1e-5);
  }
  EXPECT_GT(observed.fraction_observed(), 0.0);
  EXPECT_GT(t.forward_s + t.backward_s + t.step_s, 0.0);
}

TEST(SdfFit, RejectsAnEmptyBankAndBadSchedules) {
  SdfFitSchedule s;
  RayBank empty(s.sampling.min_depth_m, s.sampling.max_depth_m);
  auto bias = torch::zeros({1}, torch::requires_grad());
  torch::optim::Adam opt({bias});
  GridSpec spec = GridSpec::default_sdf({0, 0, 0}, {1, 1, 1});
  ObservedGridBuilder observed(spec, 0.1);
  SdfFitHistory h;
  MappingTimings t;
  const SdfPredictor predict = [&](const torch::Tensor& p) { return bias.expand({p.size(0)}); };
  EXPECT_THROW(fit_sdf(empty, predict, opt, s, observed, "fit", h, t), Error);
  s.min_rays_per_epoch = -1;
  EXPECT_THROW(s.validate("m"), Error);
  const Json bad = {{"epochs", 3}, {"frames_per_batch", 0}};
  EXPECT_THROW(LocalMappingConfig::from_json(bad, "map.mapping"), Error);
}

}  // namespace
}  // namespace higs
