// Synthetic indoor scenes: determinism, variety, placement (supported, inside
// the rooms, not interpenetrating) and the exact SDF of the room union.
#include <gtest/gtest.h>

#include <set>
#include <sstream>

#include "core/synth/objects.h"
#include "core/synth/random.h"
#include "core/synth/scene.h"
#include "core/synth/sdf.h"

namespace higs::synth {
namespace {

std::string dump(const IndoorScene& s) {
  std::ostringstream os;
  os.precision(17);
  for (const auto& r : s.rooms) os << r.min.transpose() << " " << r.max.transpose() << " " << r.height << "\n";
  for (const auto& o : s.objects) {
    os << o.instance_id << o.category << o.color << o.support_id << o.room << o.yaw_rad;
    for (const auto& p : o.parts) {
      os << static_cast<int>(p.kind) << p.center.transpose() << p.half_extents.transpose() << p.radius
         << p.half_height << p.yaw_rad;
    }
    os << "\n";
  }
  return os.str();
}

// Uniform random points inside a primitive (rejection inside its local bounds).
std::vector<Eigen::Vector3d> sample_inside(const Primitive& p, Rng& rng, int n) {
  std::vector<Eigen::Vector3d> out;
  while (static_cast<int>(out.size()) < n) {
    Eigen::Vector3d lo, hi;
    primitive_aabb(p, lo, hi);
    const Eigen::Vector3d x(rng.uniform(lo.x(), hi.x()), rng.uniform(lo.y(), hi.y()), rng.uniform(lo.z(), hi.z()));
    if (primitive_sdf(p, x) < -1e-4) out.push_back(x);
  }
  return out;
}

TEST(SynthRandom, KnownSequence) {
  // mt19937_64's 10000th output for the default seed is fixed by the C++ standard.
  std::mt19937_64 e;
  e.discard(9999);
  EXPECT_EQ(e(), 9981545732273789042ull);
  Rng a(7), b(7);
  for (int i = 0; i < 100; ++i) ASSERT_EQ(a.normal(), b.normal());
  Rng c(3);
  double sum = 0, sq = 0;
  for (int i = 0; i < 20000; ++i) {
    const double v = c.normal();
    sum += v;
    sq += v * v;
  }
  EXPECT_NEAR(sum / 20000, 0.0, 0.03);
  EXPECT_NEAR(sq / 20000, 1.0, 0.05);
}

TEST(SynthScene, SameSeedSameSceneDifferentSeedDifferent) {
  const IndoorSceneConfig cfg;
  const std::string a = dump(generate_indoor_scene(42, cfg));
  EXPECT_EQ(a, dump(generate_indoor_scene(42, cfg)));
  EXPECT_NE(a, dump(generate_indoor_scene(43, cfg)));
}

TEST(SynthScene, VarietyAcrossSeeds) {
  std::set<std::string> cats, colors;
  int l_shapes = 0, two_rooms = 0;
  for (uint64_t seed = 0; seed < 30; ++seed) {
    const IndoorScene s = generate_indoor_scene(seed);
    EXPECT_GE(s.objects.size(), 8u) << seed;
    EXPECT_LE(s.objects.size(), 20u) << seed;
    for (const auto& o : s.objects) {
      cats.insert(o.category);
      colors.insert(o.color);
    }
    bool door = false;
    for (const auto& r : s.rooms) door = door || r.is_doorway;
    two_rooms += door;
    l_shapes += (!door && s.rooms.size() == 2);
    for (const auto& r : s.rooms) {
      if (r.is_doorway) continue;
      EXPECT_GE(r.height, 2.5);
      EXPECT_LE(r.height, 3.2);
    }
  }
  EXPECT_GE(cats.size(), 12u);
  EXPECT_GE(colors.size(), 8u);
  EXPECT_GT(l_shapes, 0);
  EXPECT_GT(two_rooms, 0);
}

TEST(SynthScene, ObjectsSupportedInsideRoomsAndDisjoint) {
  Rng rng(5);
  for (uint64_t seed = 100; seed < 112; ++seed) {
    const IndoorScene s = generate_indoor_scene(seed);
    const SynthGeometry all = make_indoor_geometry(s);
    for (const auto& o : s.objects) {
      ASSERT_GE(o.room, 0);
      const Room& r = s.rooms[o.room];
      EXPECT_GE(o.aabb_min.x(), r.min.x() - 1e-9) << o.category;
      EXPECT_GE(o.aabb_min.y(), r.min.y() - 1e-9) << o.category;
      EXPECT_LE(o.aabb_max.x(), r.max.x() + 1e-9) << o.category;
      EXPECT_LE(o.aabb_max.y(), r.max.y() + 1e-9) << o.category;
      EXPECT_LT(o.aabb_max.z(), r.height) << o.category;
      if (o.support_id < 0) {
        EXPECT_NEAR(o.aabb_min.z(), 0.0, 1e-9) << o.category << " floats above the floor";
      } else {
        ASSERT_LT(o.support_id, o.instance_id);
        const SynthObject& sup = s.objects[o.support_id];
        EXPECT_TRUE(category_info(sup.category).is_support) << sup.category;
        EXPECT_NEAR(o.aabb_min.z(), sup.aabb_max.z(), 1e-9) << o.category << " on " << sup.category;
      }
      // Points inside this object are outside every other object and inside the rooms.
      SynthGeometry others;
      for (const auto& q : s.objects) {
        if (q.instance_id != o.instance_id) others.objects.push_back(q);
      }
      std::vector<Eigen::Vector3d> pts;
      for (const auto& p : o.parts) {
        for (const auto& x : sample_inside(p, rng, 40)) pts.push_back(x);
      }
      torch::Tensor t = torch::empty({static_cast<int64_t>(pts.size()), 3});
      for (size_t i = 0; i < pts.size(); ++i) {
        for (int k = 0; k < 3; ++k) t[i][k] = pts[i][k];
        ASSERT_GT(background_sdf(all, pts[i]), 0.0) << o.category << " leaves the room";
      }
      const torch::Tensor d = objects_sdf(others, t);
      EXPECT_GT(d.min().item<float>(), -1e-5f) << o.category << " " << o.instance_id << " seed " << seed;
    }
  }
}

TEST(SynthScene, ConfigJsonRoundTripAndErrors) {
  IndoorSceneConfig c;
  c.max_objects = 12;
  c.categories = {"table", "chair"};
  const IndoorSceneConfig d = IndoorSceneConfig::from_json(c.to_json(), "scene");
  EXPECT_EQ(d.to_json(), c.to_json());
  EXPECT_THROW(IndoorSceneConfig::from_json(Json{{"max_objectz", 3}}, "scene"), Error);
  EXPECT_THROW(IndoorSceneConfig::from_json(Json{{"categories", {"unicorn"}}}, "scene"), Error);
  const IndoorScene s = generate_indoor_scene(1, d);
  for (const auto& o : s.objects) EXPECT_TRUE(o.category == "table" || o.category == "chair");
}

IndoorScene l_room() {
  IndoorScene s;
  Room a, b;
  a.min = {0, 0};
  a.max = {3, 6};
  a.height = 3;
  b.min = {0, 0};
  b.max = {6, 3};
  b.height = 3;
  s.rooms = {a, b};
  return s;
}

TEST(SynthSdf, PrimitivesExact) {
  Primitive b;
  b.half_extents = {1, 2, 3};
  EXPECT_NEAR(primitive_sdf(b, {2, 0, 0}), 1.0, 1e-12);
  EXPECT_NEAR(primitive_sdf(b, {2, 3, 0}), std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(primitive_sdf(b, {0.5, 0, 0}), -0.5, 1e-12);
  b.yaw_rad = M_PI / 2;  // x and y swap roles
  EXPECT_NEAR(primitive_sdf(b, {3, 0, 0}), 1.0, 1e-12);
  Primitive c;
  c.kind = PrimitiveKind::kCylinder;
  c.radius = 1;
  c.half_height = 1;
  EXPECT_NEAR(primitive_sdf(c, {2, 0, 0}), 1.0, 1e-12);
  EXPECT_NEAR(primitive_sdf(c, {2, 0, 2}), std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(primitive_sdf(c, {0, 0, 0.25}), -0.75, 1e-12);
  Primitive s;
  s.kind = PrimitiveKind::kSphere;
  s.radius = 0.5;
  s.center = {1, 1, 1};
  EXPECT_NEAR(primitive_sdf(s, {1, 1, 3}), 1.5, 1e-12);
}

TEST(SynthSdf, LShapedRoomExactOnBothSides) {
  const IndoorScene s = l_room();
  torch::Tensor p = torch::tensor({4.0f, 2.0f, 1.5f, 2.0f, 2.0f, 1.5f, 4.0f, 4.0f, 1.5f, 1.0f, 1.0f, 0.25f,
                                   -1.0f, 1.0f, 1.0f}).view({5, 3});
  const torch::Tensor d = scene_sdf(s, p);
  EXPECT_NEAR(d[0].item<float>(), 1.0f, 1e-6);            // wall y = 3 of the x arm
  EXPECT_NEAR(d[1].item<float>(), std::sqrt(2.0f), 1e-6);  // inner corner edge at (3,3)
  EXPECT_NEAR(d[2].item<float>(), -1.0f, 1e-6);            // in the notch: 1 m from either arm
  EXPECT_NEAR(d[3].item<float>(), 0.25f, 1e-6);            // floor
  EXPECT_NEAR(d[4].item<float>(), -1.0f, 1e-6);            // behind the wall x = 0
}

TEST(SynthSdf, SceneSdfIsMinOfRoomAndObjects) {
  const IndoorScene s = generate_indoor_scene(9);
  const SynthGeometry g = make_indoor_geometry(s);
  Rng rng(1);
  torch::Tensor p = torch::empty({500, 3});
  for (int i = 0; i < 500; ++i) {
    p[i][0] = rng.uniform(-1, 10);
    p[i][1] = rng.uniform(-1, 10);
    p[i][2] = rng.uniform(-0.5, 3.5);
  }
  const torch::Tensor d = geometry_sdf(g, p);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d x(p[i][0].item<float>(), p[i][1].item<float>(), p[i][2].item<float>());
    double ref = background_sdf(g, x);
    for (const auto& o : s.objects) {
      for (const auto& q : o.parts) ref = std::min(ref, primitive_sdf(q, x));
    }
    ASSERT_NEAR(d[i].item<float>(), ref, 1e-5) << i;
  }
}

}  // namespace
}  // namespace higs::synth
