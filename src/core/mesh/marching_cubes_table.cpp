// Marching-cubes cases built from the contours on the six cube faces.
//
// Why generated: the classic 256-entry table (Lorensen & Cline 1987) leaves
// the ambiguous faces (two diagonal corners inside, two outside) to
// per-case choices, and tables built with complement symmetry resolve the
// same face differently in the two cubes that share it, which opens holes.
// Here every face is resolved by one rule that only looks at that face's
// four corner signs -- inside corners are always separated, the outside
// region is connected across the face (Nielson & Hamann 1991 discuss the
// choice) -- so the two cubes sharing a face always cut it with the same
// segments and the mesh is watertight. For the unambiguous cases the result
// is the standard table up to the triangulation of each polygon.
//
// Construction per case: on each face, walk the four edges counter-clockwise
// as seen from outside the cube. Each crossed edge is either an
// outside->inside or an inside->outside crossing; a contour segment runs from
// every outside->inside crossing to the next crossing in that order. That
// keeps the positive region on the segment's left seen from outside, which
// orients the surface with its normal towards the positive side. Each cube
// edge lies on two faces that traverse it in opposite directions, so every
// crossed edge starts exactly one segment and ends exactly one: the segments
// form closed loops. Each loop is triangulated without chords that lie in a
// cube face (see triangulate()), so the surface stays manifold across cubes.
#include "core/mesh/marching_cubes_table.h"

#include <stdexcept>
#include <vector>

namespace higs::mc {
namespace {

int lower_corner(int edge) {
  const int axis = edge / 4, j = edge % 4;
  if (axis == 0) return j << 1;
  if (axis == 1) return (j & 1) | ((j >> 1) << 2);
  return j;
}

// Cube edge joining corners a and b (which differ in exactly one bit).
int edge_between(int a, int b) {
  const int diff = a ^ b;
  const int axis = diff == 1 ? 0 : diff == 2 ? 1 : 2;
  const int c = a < b ? a : b;
  int j = 0;
  if (axis == 0) j = c >> 1;
  if (axis == 1) j = (c & 1) | ((c >> 2) << 1);
  if (axis == 2) j = c;
  return axis * 4 + j;
}

// The four corners of face (axis, side), counter-clockwise around the
// outward normal (2 * side - 1) * e_axis.
std::array<int, 4> face_corners(int axis, int side) {
  const int u = (axis + 1) % 3, v = (axis + 2) % 3;  // e_u x e_v = e_axis
  const int base = side << axis;
  std::array<int, 4> c = {base, base | (1 << u), base | (1 << u) | (1 << v), base | (1 << v)};
  if (side == 0) std::swap(c[1], c[3]);  // reverse the cycle for the -e_axis normal
  return c;
}

// Bit mask of the two cube faces (axis * 2 + side) that contain edge `edge`.
int edge_faces(int edge) {
  const int axis = edge / 4, c = lower_corner(edge);
  int mask = 0;
  for (int u = 0; u < 3; ++u) {
    if (u != axis) mask |= 1 << (u * 2 + ((c >> u) & 1));
  }
  return mask;
}

// Triangulates the polygon `loop` (edge ids) without any diagonal between
// two vertices on a common cube face. Such a diagonal lies in that face and
// the neighbouring cube may use it too, which would put four triangles on
// one edge. Small backtracking search over ears; polygons have <= 12 corners.
bool triangulate(std::vector<int>& loop, std::vector<int>& tris) {
  const int k = static_cast<int>(loop.size());
  if (k == 3) {
    tris.insert(tris.end(), loop.begin(), loop.end());
    return true;
  }
  for (int i = 0; i < k; ++i) {
    const int prev = loop[(i + k - 1) % k], ear = loop[i], next = loop[(i + 1) % k];
    if (edge_faces(prev) & edge_faces(next)) continue;
    std::vector<int> rest = loop;
    rest.erase(rest.begin() + i);
    const size_t mark = tris.size();
    tris.insert(tris.end(), {prev, ear, next});
    if (triangulate(rest, tris)) return true;
    tris.resize(mark);
  }
  return false;
}

CubeCase build_case(int index) {
  auto inside = [index](int corner) { return (index >> corner) & 1; };
  std::array<int, 12> next;
  next.fill(-1);
  for (int axis = 0; axis < 3; ++axis) {
    for (int side = 0; side < 2; ++side) {
      const auto c = face_corners(axis, side);
      int crossing_edge[4], crossing_into[4], n = 0;
      for (int i = 0; i < 4; ++i) {
        const int a = c[i], b = c[(i + 1) % 4];
        if (inside(a) == inside(b)) continue;
        crossing_edge[n] = edge_between(a, b);
        crossing_into[n] = inside(b);
        ++n;
      }
      for (int i = 0; i < n; ++i) {
        if (crossing_into[i]) next[crossing_edge[i]] = crossing_edge[(i + 1) % n];
      }
    }
  }
  CubeCase out;
  std::array<bool, 12> used{};
  for (int start = 0; start < 12; ++start) {
    if (next[start] < 0 || used[start]) continue;
    std::vector<int> loop;
    for (int e = start; !used[e]; e = next[e]) {
      used[e] = true;
      loop.push_back(e);
      if (next[e] < 0) throw std::logic_error("marching cubes: open contour");
    }
    std::vector<int> tris;
    if (!triangulate(loop, tris)) throw std::logic_error("marching cubes: no valid triangulation");
    for (size_t i = 0; i < tris.size(); ++i) {
      if (out.num_triangles * 3 + 1 > 3 * kMaxCaseTriangles) {
        throw std::logic_error("marching cubes: too many triangles");
      }
      out.edges[3 * out.num_triangles + i % 3] = static_cast<int8_t>(tris[i]);
      if (i % 3 == 2) ++out.num_triangles;
    }
  }
  return out;
}

}  // namespace

const std::array<CubeCase, 256>& cube_cases() {
  static const std::array<CubeCase, 256> cases = [] {
    std::array<CubeCase, 256> c;
    for (int i = 0; i < 256; ++i) c[i] = build_case(i);
    return c;
  }();
  return cases;
}

int cube_edge_corner(int edge, int end) {
  const int c = lower_corner(edge);
  return end == 0 ? c : c | (1 << (edge / 4));
}

}  // namespace higs::mc
