// The MLP baseline on a tiny synthetic room: the cost goes down, the SDF has
// the right sign in free space, and meshing through the generic field path
// gives the same surface as the map path for the same field.
#include <gtest/gtest.h>

#include "slam/mapping/local_mapper.h"
#include "slam/baselines/mlp_mapper.h"
#include "models/fields/sdf_map_mesh.h"
#include "support/test_decoders.h"
#include "support/room_fixtures.h"

namespace higs {
namespace {

RayBank tiny_bank(const SdfSamplingConfig& sampling) {
  return test::synth_room_bank(3, 6, 48, 36, sampling);
}

TEST(MlpMapper, FitsTheRoom) {
  MlpMappingConfig c;
  EXPECT_EQ(c.epochs, 100);  // the paper's baseline schedule
  c.epochs = 30;
  c.frames_per_batch = 3;
  c.min_rays_per_epoch = 0;
  c.mlp.hidden_dim = 64;  // small for the test; the schedule is the real one
  const RayBank bank = tiny_bank(c.sampling);
  const MlpMappingResult r = map_mlp(bank, c);
  ASSERT_EQ(r.epoch_loss.size(), 30u);
  EXPECT_EQ(r.steps, 30 * 2);
  EXPECT_LT(r.epoch_loss.back(), 0.7 * r.epoch_loss.front());
  std::printf("timings %s\n", r.timings.to_json().dump().c_str());
  EXPECT_FALSE(r.mlp->is_training());
  int64_t numel = 0;
  for (const auto& p : r.mlp->parameters()) numel += p.numel();
  EXPECT_EQ(r.parameter_bytes(), 4 * numel);
  ASSERT_TRUE(r.observed);
  EXPECT_EQ(r.observed->spec().bounds_min, r.bounds.bounds_min);

  SdfSamplingConfig probe = c.sampling;
  probe.surface_samples = 0;
  probe.stratified_samples = 8;
  const auto s = sample_sdf_rays(bank, bank.frames_with_rays(), probe);
  const auto h = r.sdf_no_grad(s.points, 1000);  // chunked like meshing
  const auto free = s.bound > 0.5;
  EXPECT_GT((h.masked_select(free) > 0).to(torch::kFloat64).mean().item<double>(), 0.9);
  torch::NoGradGuard no_grad;
  IsdfMlp mlp = r.mlp;
  EXPECT_TRUE(torch::allclose(h, mlp->forward(s.points), 1e-5, 1e-6));
}

TEST(MlpMapper, RejectsBadConfig) {
  EXPECT_THROW(MlpMappingConfig::from_json({{"weight_decay", -1.0}}, "mlp"), Error);
  EXPECT_THROW(MlpMappingConfig::from_json({{"learning_rte", 0.1}}, "mlp"), Error);
  const MlpMappingConfig c = MlpMappingConfig::from_json({{"epochs", 7}, {"mlp", {{"hidden_dim", 32}}}}, "mlp");
  EXPECT_EQ(c.epochs, 7);
  EXPECT_EQ(c.mlp.hidden_dim, 32);
  EXPECT_EQ(MlpMappingConfig::from_json(c.to_json(), "mlp").to_json(), c.to_json());
}

TEST(ObservedMesh, FieldPathMatchesTheMapPath) {
  LocalMappingConfig c;
  c.initialisation = "no-e";
  c.epochs = 3;
  c.min_rays_per_epoch = 0;
  const RayBank bank = tiny_bank(c.sampling);
  const LocalMappingResult m = map_local(bank, test::mean_decoder(), c);
  const SdfMap map = SdfMap::single(m.field, m.observed);
  MarchingCubesConfig mc;
  mc.voxel_size_m = 0.05;
  const TriangleMesh a = extract_sdf_map_mesh(map, mc);
  SdfField field = m.field;
  const TriangleMesh b = extract_field_mesh(
      [field](const torch::Tensor& p) mutable { return field->sdf_no_grad(p); }, field->grid()->spec(),
      m.observed, mc);
  ASSERT_GT(a.num_faces(), 0);
  EXPECT_TRUE(torch::equal(a.faces, b.faces));
  EXPECT_TRUE(torch::equal(a.vertices, b.vertices));
}

}  // namespace
}  // namespace higs
