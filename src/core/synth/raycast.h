// Exact ray casting against the synthetic world: analytic ray-box (slab),
// ray-capped-cylinder, ray-sphere and ray-rectangle tests. Objects are found
// through a bounding volume hierarchy over the object AABBs (or, for
// comparison, by testing every object's AABB, or every primitive).
//
// A ray only reports surfaces it enters at t > t_min: a ray that starts inside
// a solid does not see that solid's own surface.
#pragma once
#include <torch/types.h>

#include <memory>

#include "core/synth/geometry.h"

namespace higs::synth {

enum class RayAccel {
  kBruteForce,   // every primitive of every object (reference)
  kAabbCulling,  // per-object AABB test before the parts
  kBvh,          // BVH over object AABBs, near child first, early exit
};

struct RayHits {
  torch::Tensor t;         // [N] float32 distance along the unit direction; +inf = no hit
  torch::Tensor instance;  // [N] int32 object instance id >= 0 or BackgroundId (< 0)
  torch::Tensor normal;    // [N,3] float32 unit surface normal, facing the ray origin side
  torch::Tensor object;    // [N] int32 index into geometry().objects, -1 for background
};

class RayCaster {
 public:
  explicit RayCaster(SynthGeometry geometry, RayAccel accel = RayAccel::kBvh);
  ~RayCaster();
  RayCaster(RayCaster&&) noexcept;
  RayCaster& operator=(RayCaster&&) noexcept;

  // origins, dirs: [N,3] float32 world frame (dirs are normalised here);
  // t_max: hits beyond it are dropped. Parallel over rays.
  RayHits cast(const torch::Tensor& origins, const torch::Tensor& dirs,
               double t_max = 1e9, double t_min = 1e-6) const;

  // Raw-pointer form for renderers: rays [n] with unit directions (xyz
  // interleaved, double); outputs may be null except t. Not parallel itself.
  void cast_raw(const double* origins, const double* dirs, int64_t n, double t_max, double t_min,
                double* t, int32_t* instance, int32_t* object, double* normal) const;

  const SynthGeometry& geometry() const;
  RayAccel accel() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace higs::synth
