// Local mapping on a tiny synthetic room: the cost goes down and the SDF has
// the right sign at free-space and behind-surface points.
#include <gtest/gtest.h>

#include <cmath>

#include "core/grid/grid_allocation.h"

#include "models/fields/sdf_map_io.h"
#include "slam/mapping/local_mapper.h"
#include "slam/sdf/observed_grid.h"
#include "support/test_decoders.h"
#include "support/room_fixtures.h"

namespace higs {
namespace {

RayBank tiny_room_bank(const SdfSamplingConfig& sampling) {
  return test::synth_room_bank(3, 8, 64, 48, sampling);
}

// Random features (the tests are about the optimisation), 15 epochs of one
// pass over the 8 frames, 2 frames per step.
LocalMappingConfig optimisation_config() {
  LocalMappingConfig c;
  c.initialisation = "no-e";
  c.epochs = 15;
  c.frames_per_batch = 2;
  c.learning_rate = 0.05;
  c.min_rays_per_epoch = 0;
  return c;
}

TEST(LocalMapper, ReducesTheLossAndGetsTheSignRight) {
  LocalMappingConfig c = optimisation_config();
  c.grid.levels[1].sparse = false;  // every vertex optimised (the sparse level: below)
  const RayBank bank = tiny_room_bank(c.sampling);
  LocalMappingResult r = map_local(bank, test::mean_decoder(), c);
  ASSERT_EQ(r.epoch_loss.size(), 15u);
  EXPECT_EQ(r.steps, 15 * 4);
  EXPECT_LT(r.epoch_loss.back(), 0.5 * r.epoch_loss.front());
  EXPECT_GT(r.timings.total_s, 0.0);

  // Fresh rays: free-space samples (b > 0.3) should be positive, samples
  // well behind the measured surface negative.
  SdfSamplingConfig probe = c.sampling;
  probe.surface_samples = 0;
  probe.stratified_samples = 8;
  const auto s = sample_sdf_rays(bank, bank.frames_with_rays(), probe);
  const auto h = r.field->sdf_no_grad(s.points);
  const auto free = s.bound > 0.5;
  const double free_ok = (h.masked_select(free) > 0).to(torch::kFloat64).mean().item<double>();
  EXPECT_GT(free_ok, 0.95);

  // Behind the surface: 6 cm along each ray beyond the measured depth.
  SdfSamplingConfig surf = c.sampling;
  surf.stratified_samples = 0;
  surf.surface_samples = 1;
  const auto on = sample_sdf_rays(bank, bank.frames_with_rays(), surf);
  const auto t = bank.t_world_sensor().index_select(0, on.frame);
  const auto dir = on.points - t;
  const auto behind = on.points + 0.06 * dir / dir.norm(2, 1, true);
  const auto hb = r.field->sdf_no_grad(behind);
  EXPECT_GT((hb < 0).to(torch::kFloat64).mean().item<double>(), 0.8);
  const auto hs = r.field->sdf_no_grad(on.points);
  EXPECT_LT(hs.abs().mean().item<double>(), 0.05);

  // The observed grid covers the sampled space.
  ASSERT_TRUE(r.observed);
  EXPECT_EQ(r.observed->spec().bounds_min, r.field->grid()->spec().bounds_min);
}

TEST(LocalMapper, CoarseToFineKeepsTheFineLevelUntouchedAtFirst) {
  LocalMappingConfig c;
  c.initialisation = "no-e";
  c.epochs = 2;
  c.coarse_only_epochs = 2;
  c.frames_per_batch = 4;
  c.min_rays_per_epoch = 0;
  c.init.type = "zeros";
  c.init.grow_type = "zeros";  // the sparse fine level's rows start at zero too
  const RayBank bank = tiny_room_bank(c.sampling);
  LocalMappingResult r = map_local(bank, test::mean_decoder(), c);
  EXPECT_EQ(r.field->grid()->level_features(1).abs().max().item<double>(), 0.0);
  EXPECT_GT(r.field->grid()->level_features(0).abs().max().item<double>(), 0.0);
}

TEST(LocalMapper, SparseFineLevelStoresOnlyTheNearSurfaceBandAndKeepsTheSurface) {
  // The same room mapped with a dense and with a sparse fine level: the sparse
  // one stores fewer rows, all within reach of the surface, and finds the
  // surface as well as the dense one.
  LocalMappingConfig c = optimisation_config();
  const RayBank bank = tiny_room_bank(c.sampling);
  c.grid.levels[1].sparse = false;
  LocalMappingResult dense = map_local(bank, test::mean_decoder(), c);
  c.grid.levels[1].sparse = true;
  c.grid.sparse_distance_m = 0.1;
  LocalMappingResult sparse = map_local(bank, test::mean_decoder(), c);
  const auto& g = sparse.field->grid();
  ASSERT_TRUE(g->spec().levels[1].sparse);
  const int64_t rows = g->num_feature_rows(1);
  EXPECT_GT(rows, 0);
  EXPECT_LT(rows, dense.field->grid()->num_feature_rows(1));
  EXPECT_LT(g->total_memory_bytes(), dense.field->grid()->total_memory_bytes());
  // Every stored vertex is within the band (plus the cell diagonal) of a surface point.
  const GridSpec& spec = g->spec();
  const auto ids = stored_vertex_ids(g->level_index(1));
  const auto r = spec.resolution(1);
  const auto ijk = torch::stack({ids.div(r[1] * r[2], "floor"), ids.div(r[2], "floor").remainder(r[1]), ids.remainder(r[2])}, 1);
  const auto lo = torch::tensor({spec.bounds_min.x(), spec.bounds_min.y(), spec.bounds_min.z()});
  const auto vertices = (ijk.to(torch::kFloat64) * spec.levels[1].voxel_size_m + lo).to(torch::kFloat32);
  const auto surface = bank.surface_points(bank.num_rays());
  const double far = std::get<0>(torch::cdist(vertices, surface).min(1)).max().item<double>();
  EXPECT_LE(far, 0.1 + 0.1 * std::sqrt(3.0) + 1e-4);

  SdfSamplingConfig surf = c.sampling;
  surf.stratified_samples = 0;
  surf.surface_samples = 1;
  const auto on = sample_sdf_rays(bank, bank.frames_with_rays(), surf);
  const double err_dense = dense.field->sdf_no_grad(on.points).abs().mean().item<double>();
  const double err_sparse = sparse.field->sdf_no_grad(on.points).abs().mean().item<double>();
  EXPECT_LT(err_sparse, 0.05);
  EXPECT_LT(err_sparse, 1.5 * err_dense + 0.005);
}

TEST(LocalMapper, RejectsFramesWithoutDepth) {
  LocalMappingConfig c;
  RayBank bank(c.sampling.min_depth_m, c.sampling.max_depth_m);
  Frame f;
  f.camera = PinholeCamera::from_fov(8, 6, 60);
  f.depth = torch::zeros({6, 8});
  bank.add_frame(f);
  EXPECT_THROW(map_local(bank, test::mean_decoder(), c), Error);
}

TEST(ObservedGrid, MarksTheCellsOfAddedPoints) {
  GridSpec spec = GridSpec::default_sdf({0, 0, 0}, {2, 2, 2});
  ObservedGridBuilder b(spec, 0.1);
  b.add(torch::tensor({{0.55f, 0.55f, 0.55f}, {5.0f, 5.0f, 5.0f}}));
  const SdfMap map = SdfMap::single(SdfField(HierarchicalGrid(spec), test::mean_decoder()), b.build());
  const auto m = observed_mask(map, torch::tensor({{0.52f, 0.58f, 0.51f}, {1.5f, 1.5f, 1.5f}}));
  EXPECT_TRUE(m[0].item<bool>());
  EXPECT_FALSE(m[1].item<bool>());
  EXPECT_GT(b.fraction_observed(), 0.0);
}

}  // namespace
}  // namespace higs
