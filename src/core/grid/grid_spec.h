// Layout of a hierarchical implicit grid (Definition 1, Sec. 4.1 of the paper;
// docs/ARCHITECTURE.md): axis-aligned bounds in the submap frame and, per level,
// the voxel size, the feature dimension and whether features are dense or sparse.
//
// Grids are vertex-based: vertex (i,j,k) of level l sits at
//   bounds_min + (i,j,k) * voxel_size_m(l).
// A level has resolution(l) = ceil((max - min) / voxel) + 1 vertices per axis,
// so its last vertex reaches or passes bounds_max and every point inside the
// bounds lies in a full cell of 8 vertices.
//
// JSON form:
//   {"bounds_min": [x,y,z], "bounds_max": [x,y,z],
//    "levels": [{"voxel_size_m": 0.5, "feature_dim": 4, "sparse": false}, ...]}
// Levels are ordered coarse (l = 0) to fine.
#pragma once
#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/base/config.h"

namespace higs {

struct LevelSpec {
  double voxel_size_m = 0.1;
  int feature_dim = 4;
  // Sparse levels store features only for allocated cells (lookup tensor Q_l,
  // -1 = no feature); dense levels store one feature per vertex.
  bool sparse = false;

  static LevelSpec from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

struct GridSpec {
  Eigen::Vector3d bounds_min{-5.0, -5.0, -1.0};
  Eigen::Vector3d bounds_max{5.0, 5.0, 3.0};
  // Default: the default geometry grid (2 dense levels, 0.5 m and 0.1 m, 4 features).
  std::vector<LevelSpec> levels{{0.5, 4, false}, {0.1, 4, false}};

  static GridSpec from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error

  int num_levels() const { return static_cast<int>(levels.size()); }
  // Vertices per axis [X, Y, Z] of level l.
  std::array<int64_t, 3> resolution(int level) const;
  // X * Y * Z of level l (the number of rows of a dense level's feature tensor).
  int64_t num_vertices(int level) const;
  // Sum of d_l over all levels: the width of a query result.
  int64_t total_feature_dim() const;
  // Column where level l starts in a query result (sum of d_k for k < l).
  int64_t feature_offset(int level) const;
  // World position of vertex (i,j,k) of level l (submap frame).
  Eigen::Vector3d vertex_position(int level, int64_t i, int64_t j, int64_t k) const;
  bool operator==(const GridSpec& o) const;
  bool operator!=(const GridSpec& o) const { return !(*this == o); }

  // the default levels over the given bounds.
  // Geometry (SDF): 2 dense levels 0.5 m / 0.1 m x 4 features (decoder input 8).
  static GridSpec default_sdf(const Eigen::Vector3d& bounds_min, const Eigen::Vector3d& bounds_max);
  // Vision-language: 2 sparse levels 0.5 m / 0.1 m x 64 features (decoder input 128).
  static GridSpec default_vl(const Eigen::Vector3d& bounds_min, const Eigen::Vector3d& bounds_max);
};

inline bool operator==(const LevelSpec& a, const LevelSpec& b) {
  return a.voxel_size_m == b.voxel_size_m && a.feature_dim == b.feature_dim &&
         a.sparse == b.sparse;
}

}  // namespace higs
