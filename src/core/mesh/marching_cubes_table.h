// Marching-cubes case table, generated at start-up from the cube's face
// contours instead of being typed in (see the .cpp for the construction).
//
// Cube conventions: corner k sits at offset (k & 1, (k >> 1) & 1, (k >> 2) & 1);
// edge e = axis * 4 + j joins corner cube_edge_corner(e, 0) (lower along
// `axis`) to cube_edge_corner(e, 1). Bit k of a case index is set when corner
// k is inside (value below the iso level).
#pragma once
#include <array>
#include <cstdint>

namespace higs::mc {

constexpr int kMaxCaseTriangles = 12;

struct CubeCase {
  int num_triangles = 0;
  // Edge ids, three per triangle, counter-clockwise seen from the outside
  // (positive) side.
  std::array<int8_t, 3 * kMaxCaseTriangles> edges{};
};

// The 256 cases (case 0 and 255 have no triangles).
const std::array<CubeCase, 256>& cube_cases();

// Corner `end` (0 = lower, 1 = upper) of cube edge `edge`.
int cube_edge_corner(int edge, int end);

// Axis (0 = x, 1 = y, 2 = z) along which cube edge `edge` runs.
inline int cube_edge_axis(int edge) { return edge / 4; }

}  // namespace higs::mc
