#include "core/synth/outdoor.h"

#include <Eigen/Geometry>

#include <cmath>

#include "core/synth/random.h"
#include "core/synth/scene.h"

namespace higs::synth {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

class OutdoorBuilder {
 public:
  OutdoorBuilder(uint64_t seed, const OutdoorWorldConfig& cfg) : cfg_(cfg), rng_(derive_seed(seed, 21)) {
    world_.seed = seed;
    world_.config = cfg;
  }

  OutdoorWorld run() {
    const double e = cfg_.extent_m();
    world_.ground_min = Vector2d(0, 0);
    world_.ground_max = Vector2d(e, e);
    const double pitch = cfg_.block_size_m + cfg_.street_width_m;
    for (int i = 0; i < cfg_.blocks_x; ++i) {
      for (int j = 0; j < cfg_.blocks_y; ++j) {
        const Vector2d lo(cfg_.street_width_m + i * pitch, cfg_.street_width_m + j * pitch);
        const Vector2d hi = lo + Vector2d::Constant(cfg_.block_size_m);
        if (rng_.bernoulli(cfg_.courtyard_prob)) {
          courtyard(lo, hi);
        } else {
          lots(lo, hi);
        }
        kerbs(lo, hi);
      }
    }
    return world_;
  }

 private:
  void add(const std::string& category, const std::string& color, const Vector3d& rgb,
           std::vector<Primitive> parts, double yaw = 0.0) {
    SynthObject o;
    o.instance_id = static_cast<int>(world_.objects.size());
    o.category = category;
    o.color = color;
    o.rgb = rgb;
    o.parts = std::move(parts);
    o.yaw_rad = yaw;
    parts_aabb(o.parts, o.aabb_min, o.aabb_max);
    world_.objects.push_back(std::move(o));
  }

  double height() { return rng_.uniform(cfg_.min_building_height_m, cfg_.max_building_height_m); }

  void building(const Vector2d& lo, const Vector2d& hi) {
    const double h = height();
    const Vector2d c = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
    std::vector<Primitive> parts{make_box(Vector3d(c.x(), c.y(), h / 2), Vector3d(half.x(), half.y(), h / 2))};
    if (rng_.bernoulli(0.3)) {  // a set-back upper tier or a round tower on the roof
      const double h2 = rng_.uniform(3.0, 8.0);
      if (rng_.bernoulli(0.5)) {
        parts.push_back(make_box(Vector3d(c.x(), c.y(), h + h2 / 2), Vector3d(half.x() * 0.6, half.y() * 0.6, h2 / 2)));
      } else {
        parts.push_back(make_cylinder(Vector3d(c.x(), c.y(), h + h2 / 2), 0.45 * std::min(half.x(), half.y()), h2 / 2));
      }
    }
    const double g = rng_.uniform(0.45, 0.85);
    add("building", "gray", Vector3d(g, g * 0.97, g * 0.93), std::move(parts));
  }

  // One to four buildings on lots with a set-back from the kerb.
  void lots(const Vector2d& lo, const Vector2d& hi) {
    const int nx = static_cast<int>(rng_.uniform_int(1, 2)), ny = static_cast<int>(rng_.uniform_int(1, 2));
    const Vector2d cell = (hi - lo).cwiseQuotient(Vector2d(nx, ny));
    for (int a = 0; a < nx; ++a) {
      for (int b = 0; b < ny; ++b) {
        const Vector2d l = lo + cell.cwiseProduct(Vector2d(a, b));
        const double s0 = rng_.uniform(1.0, 3.0), s1 = rng_.uniform(1.0, 3.0);
        building(l + Vector2d(s0, s1), l + cell - Vector2d(rng_.uniform(1.0, 3.0), rng_.uniform(1.0, 3.0)));
      }
    }
  }

  // A ring of four buildings round an open yard with a tree in it.
  void courtyard(const Vector2d& lo, const Vector2d& hi) {
    const double s = 1.5, d = rng_.uniform(6.0, 8.0);
    const Vector2d a = lo + Vector2d(s, s), b = hi - Vector2d(s, s);
    building(a, Vector2d(b.x(), a.y() + d));                          // south
    building(Vector2d(a.x(), b.y() - d), b);                          // north
    building(Vector2d(a.x(), a.y() + d + 0.5), Vector2d(a.x() + d, b.y() - d - 0.5));  // west
    building(Vector2d(b.x() - d, a.y() + d + 0.5), Vector2d(b.x(), b.y() - d - 0.5));  // east
    tree(0.5 * (lo + hi));
  }

  void tree(const Vector2d& p) {
    const double trunk = rng_.uniform(2.5, 4.0), crown = rng_.uniform(1.4, 2.2);
    add("tree", "green", Vector3d(0.2, 0.5, 0.2),
        {make_cylinder(Vector3d(p.x(), p.y(), trunk / 2), 0.2, trunk / 2),
         make_sphere(Vector3d(p.x(), p.y(), trunk + 0.6 * crown), crown)});
  }

  // Trees or poles on the pavement and parked cars along each side of a block.
  void kerbs(const Vector2d& lo, const Vector2d& hi) {
    for (int side = 0; side < 4; ++side) {
      const bool along_x = side < 2;
      const double fixed = side == 0 ? lo.y() : side == 1 ? hi.y() : side == 2 ? lo.x() : hi.x();
      const double out = (side == 0 || side == 2) ? -1.0 : 1.0;  // away from the block
      const double a0 = along_x ? lo.x() : lo.y(), a1 = along_x ? hi.x() : hi.y();
      const int slots = std::max(1, static_cast<int>((a1 - a0) / cfg_.tree_spacing_m));
      for (int k = 0; k < slots; ++k) {
        const double along = a0 + (k + 0.5) * (a1 - a0) / slots + rng_.uniform(-1.0, 1.0);
        auto at = [&](double offset) {
          return along_x ? Vector2d(along, fixed + out * offset) : Vector2d(fixed + out * offset, along);
        };
        const double u = rng_.uniform();
        if (u < 0.5) {
          tree(at(2.0));
        } else if (rng_.bernoulli(cfg_.pole_prob)) {
          const double h = rng_.uniform(4.0, 6.0);
          const Vector2d p = at(1.2);
          add("pole", "gray", Vector3d(0.4, 0.4, 0.42), {make_cylinder(Vector3d(p.x(), p.y(), h / 2), 0.1, h / 2)});
        }
        if (rng_.bernoulli(cfg_.car_prob)) car(at(3.6), along_x ? 0.0 : kPi / 2);
      }
    }
  }

  void car(const Vector2d& p, double yaw) {
    static const char* names[] = {"red", "blue", "white", "black", "gray", "yellow"};
    static const Vector3d cols[] = {{0.8, 0.1, 0.1}, {0.1, 0.2, 0.8}, {0.95, 0.95, 0.95},
                                    {0.08, 0.08, 0.08}, {0.5, 0.5, 0.5}, {0.9, 0.8, 0.1}};
    const int c = static_cast<int>(rng_.uniform_int(0, 5));
    const double dx = std::cos(yaw), dy = std::sin(yaw);
    const double shift = rng_.uniform(-0.4, 0.2);  // cabin towards the rear
    add("car", names[c], cols[c],
        {make_box(Vector3d(p.x(), p.y(), 0.55), Vector3d(2.1, 0.9, 0.35), yaw),
         make_box(Vector3d(p.x() + shift * dx, p.y() + shift * dy, 1.2), Vector3d(1.1, 0.8, 0.3), yaw)},
        yaw);
  }

  OutdoorWorldConfig cfg_;
  Rng rng_;
  OutdoorWorld world_;
};

}  // namespace

OutdoorWorld generate_outdoor_world(uint64_t seed, const OutdoorWorldConfig& config) {
  config.validate("outdoor_world");
  return OutdoorBuilder(seed, config).run();
}

SynthGeometry make_outdoor_geometry(const OutdoorWorld& world, const Vector3d& ground_rgb) {
  SynthGeometry g;
  g.objects = world.objects;
  g.free_space = FreeSpaceKind::kAboveGround;
  g.ground_z = 0.0;
  SurfaceRect r;
  r.axis = 2;
  r.plane = 0.0;
  r.normal_sign = 1;
  r.lo = world.ground_min;
  r.hi = world.ground_max;
  r.background_id = kFloor;
  r.rgb = ground_rgb;
  g.background.push_back(r);
  return g;
}

Trajectory street_trajectory(const OutdoorWorld& world, const StreetTrajectoryConfig& cfg) {
  cfg.validate("street_trajectory");
  const OutdoorWorldConfig& w = world.config;
  const double pitch = w.block_size_m + w.street_width_m;
  // Street centre lines x_k = k * pitch + street/2; loop round the inner blocks.
  auto line = [&](int k) { return k * pitch + 0.5 * w.street_width_m; };
  const int nx = w.blocks_x, ny = w.blocks_y;
  const double x0 = line(nx > 2 ? 1 : 0), x1 = line(nx > 2 ? nx - 1 : nx);
  const double y0 = line(ny > 2 ? 1 : 0), y1 = line(ny > 2 ? ny - 1 : ny);
  const double R = cfg.corner_radius_m;
  const double lx = x1 - x0 - 2 * R, ly = y1 - y0 - 2 * R, arc = 0.5 * kPi * R;
  const double seg[8] = {lx, arc, ly, arc, lx, arc, ly, arc};
  double total = 0;
  for (double s : seg) total += s;
  // Counter-clockwise: along +x at y0, up +y at x1, back -x at y1, down -y at x0.
  const Vector2d starts[4] = {{x0 + R, y0}, {x1, y0 + R}, {x1 - R, y1}, {x0, y1 - R}};
  const Vector2d centres[4] = {{x1 - R, y0 + R}, {x1 - R, y1 - R}, {x0 + R, y1 - R}, {x0 + R, y0 + R}};
  Trajectory traj;
  for (int i = 0; i < cfg.num_poses; ++i) {
    double s = std::fmod(cfg.speed_mps * i / cfg.rate_hz, total);
    Vector2d p, fwd;
    for (int k = 0; k < 8; ++k) {
      if (s > seg[k] && k < 7) {
        s -= seg[k];
        continue;
      }
      const int side = k / 2;
      const double heading = side * kPi / 2;
      if (k % 2 == 0) {
        fwd = Vector2d(std::cos(heading), std::sin(heading));
        p = starts[side] + s * fwd;
      } else {
        const double a = heading - kPi / 2 + s / R;  // angle on the corner circle
        p = centres[side] + R * Vector2d(std::cos(a), std::sin(a));
        fwd = Vector2d(-std::sin(a), std::cos(a));
      }
      break;
    }
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    const Vector3d f(fwd.x(), fwd.y(), 0), up = Vector3d::UnitZ();
    T.block<3, 1>(0, 0) = f;
    T.block<3, 1>(0, 1) = up.cross(f);
    T.block<3, 1>(0, 2) = up;
    T.block<3, 1>(0, 3) = Vector3d(p.x(), p.y(), cfg.height_m);
    traj.T_world_cam.push_back(T);
    traj.timestamps_s.push_back(i / cfg.rate_hz);
  }
  return traj;
}

}  // namespace higs::synth
