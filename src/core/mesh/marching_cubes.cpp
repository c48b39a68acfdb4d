#include "core/mesh/marching_cubes.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "core/mesh/marching_cubes_table.h"
#include "core/mesh/mesh_ops.h"
#include "core/base/progress.h"
#include "core/base/tensor_check.h"

namespace higs {
namespace {

// Lattices with more points than this report progress.
constexpr int64_t kProgressMinPoints = int64_t{1} << 22;
// Points per call of the SDF function at most: a decoder's activations for
// 64k points (64 x 4 bytes each, 16 MB) stay below glibc's mmap threshold and
// are reused between calls instead of being mapped and faulted in anew.
constexpr size_t kEvalBatch = size_t{1} << 16;

struct Lattice {
  Eigen::Vector3d origin;
  double voxel = 0;
  int64_t nx = 0, ny = 0, nz = 0;
  int64_t layer_size() const { return nx * ny; }
};

// Fills lattice layers [z0, z1) into sdf/valid (z-major, then y, then x).
using LayerFill = std::function<void(int64_t z0, int64_t z1, float* sdf, uint8_t* valid)>;

// Streams the lattice through two layers at a time. Vertex ids live on the
// lattice edges (one id per crossed edge), so a vertex shared by up to four
// cubes is created once: x/y edges of the lower and upper layer plus the z
// edges between them.
class Marcher {
 public:
  Marcher(const Lattice& lat, double iso) : lat_(lat), iso_(static_cast<float>(iso)) {
    const int64_t n = lat.layer_size();
    xy_low_.assign(2 * n, -1);
    xy_high_.assign(2 * n, -1);
    z_edges_.assign(n, -1);
    cases_.resize((lat.nx - 1) * (lat.ny - 1));
  }

  // Triangulates the cubes between lattice layer z (values v0, flags ok0)
  // and z + 1 (v1, ok1).
  void cube_layer(int64_t z, const float* v0, const uint8_t* ok0, const float* v1,
                  const uint8_t* ok1) {
    const int64_t nx = lat_.nx, cx = nx - 1, cy = lat_.ny - 1;
    // Case indices in parallel: most cubes are empty and skipped below.
    at::parallel_for(0, cy, 16, [&](int64_t y0, int64_t y1) {
      for (int64_t y = y0; y < y1; ++y) {
        for (int64_t x = 0; x < cx; ++x) {
          int code = 0;
          bool all_valid = true;
          for (int k = 0; k < 8; ++k) {
            const int64_t i = (y + ((k >> 1) & 1)) * nx + x + (k & 1);
            const float* v = (k & 4) ? v1 : v0;
            const uint8_t* ok = (k & 4) ? ok1 : ok0;
            all_valid = all_valid && ok[i];
            code |= (v[i] < iso_ ? 1 : 0) << k;
          }
          cases_[y * cx + x] = all_valid ? static_cast<uint8_t>(code) : 0;
        }
      }
    });
    const auto& table = mc::cube_cases();
    for (int64_t y = 0; y < cy; ++y) {
      for (int64_t x = 0; x < cx; ++x) {
        const int code = cases_[y * cx + x];
        if (code == 0 || code == 255) continue;
        const mc::CubeCase& c = table[code];
        for (int t = 0; t < 3 * c.num_triangles; ++t) {
          faces_.push_back(edge_vertex(x, y, z, c.edges[t], v0, v1));
        }
      }
    }
    std::swap(xy_low_, xy_high_);
    std::fill(xy_high_.begin(), xy_high_.end(), -1);
    std::fill(z_edges_.begin(), z_edges_.end(), -1);
  }

  TriangleMesh take_mesh() {
    TriangleMesh mesh;
    const auto nv = static_cast<int64_t>(vertices_.size() / 3);
    const auto nf = static_cast<int64_t>(faces_.size() / 3);
    mesh.vertices = torch::from_blob(vertices_.data(), {nv, 3}, torch::kFloat32).clone();
    mesh.faces = torch::from_blob(faces_.data(), {nf, 3}, torch::kInt64).clone();
    return mesh;
  }

 private:
  // Id of the vertex on cube edge `edge` of cube (x, y, z), created on first use.
  int64_t edge_vertex(int64_t x, int64_t y, int64_t z, int edge, const float* v0,
                      const float* v1) {
    const int c0 = mc::cube_edge_corner(edge, 0);
    const int axis = mc::cube_edge_axis(edge);
    const int64_t px = x + (c0 & 1), py = y + ((c0 >> 1) & 1);
    const bool high = (c0 >> 2) & 1;
    const int64_t p = py * lat_.nx + px;
    int64_t& id = axis == 2 ? z_edges_[p] : (high ? xy_high_ : xy_low_)[2 * p + axis];
    if (id >= 0) return id;
    // Lower end value and upper end value along the edge.
    const float a = (high ? v1 : v0)[p];
    const float b = axis == 2 ? v1[p] : (high ? v1 : v0)[p + (axis == 0 ? 1 : lat_.nx)];
    const double t = std::clamp((double(iso_) - a) / (double(b) - a), 0.0, 1.0);
    double pos[3] = {double(px), double(py), double(z + (high ? 1 : 0))};
    pos[axis] += t;
    id = static_cast<int64_t>(vertices_.size() / 3);
    for (int k = 0; k < 3; ++k) {
      vertices_.push_back(static_cast<float>(lat_.origin[k] + pos[k] * lat_.voxel));
    }
    return id;
  }

  Lattice lat_;
  float iso_;
  std::vector<int64_t> xy_low_, xy_high_, z_edges_;
  std::vector<uint8_t> cases_;
  std::vector<float> vertices_;
  std::vector<int64_t> faces_;
};

// Runs the marcher over the whole lattice, asking `fill` for
// `layers_per_fill` new layers at a time (the last layer of a slab is kept as
// the first of the next, so every point is evaluated once).
TriangleMesh march(const Lattice& lat, const LayerFill& fill, int64_t layers_per_fill,
                   double iso, bool compute_normals) {
  TriangleMesh empty;
  empty.vertices = torch::zeros({0, 3}, torch::kFloat32);
  empty.faces = torch::zeros({0, 3}, torch::kInt64);
  if (lat.nx < 2 || lat.ny < 2 || lat.nz < 2) return empty;
  const int64_t n = lat.layer_size();
  const int64_t slab = std::clamp<int64_t>(layers_per_fill, 1, lat.nz - 1);
  std::vector<float> sdf((slab + 1) * n);
  std::vector<uint8_t> valid((slab + 1) * n);
  Marcher marcher(lat, iso);
  std::unique_ptr<Progress> progress;
  if (n * lat.nz > kProgressMinPoints) {
    progress = std::make_unique<Progress>("marching cubes", lat.nz - 1);
  }
  fill(0, 1, sdf.data(), valid.data());  // slot 0 holds lattice layer z
  for (int64_t z = 0; z + 1 < lat.nz;) {
    const int64_t z1 = std::min(lat.nz, z + 1 + slab);
    fill(z + 1, z1, sdf.data() + n, valid.data() + n);
    const int64_t layers = z1 - z;  // slots 0 .. layers-1 hold layers z .. z1-1
    for (int64_t k = 0; k + 1 < layers; ++k) {
      marcher.cube_layer(z + k, sdf.data() + k * n, valid.data() + k * n,
                         sdf.data() + (k + 1) * n, valid.data() + (k + 1) * n);
      if (progress) progress->advance();
    }
    std::copy_n(sdf.data() + (layers - 1) * n, n, sdf.data());
    std::copy_n(valid.data() + (layers - 1) * n, n, valid.data());
    z = z1 - 1;
  }
  if (progress) progress->finish();
  TriangleMesh mesh = marcher.take_mesh();
  if (compute_normals) mesh.normals = compute_vertex_normals(mesh);
  return mesh;
}

// Which lattice points lie in a flagged cell of a CellMask: per axis, the
// mask cell holding each lattice coordinate is precomputed (-1 = outside the
// mask; a point on the mask's upper face belongs to the last cell), so a
// query is three table reads and one flag read.
class LatticeNeed {
 public:
  LatticeNeed(const Lattice& lat, const CellMask& mask) : lat_(lat), mask_(mask) {
    TORCH_CHECK(mask.voxel_size_m > 0 && mask.origin.allFinite(), "extract_mesh: cell mask needs a voxel size > 0");
    TORCH_CHECK(static_cast<int64_t>(mask.flags.size()) == mask.cells[0] * mask.cells[1] * mask.cells[2],
                "extract_mesh: cell mask has ", mask.flags.size(), " flags for ", mask.cells[0], "x",
                mask.cells[1], "x", mask.cells[2], " cells");
    const int64_t dims[3] = {lat.nx, lat.ny, lat.nz};
    for (int a = 0; a < 3; ++a) {
      cell_of_[a].resize(size_t(dims[a]));
      for (int64_t i = 0; i < dims[a]; ++i) {
        const double u = (lat.origin[a] + double(i) * lat.voxel - mask.origin[a]) / mask.voxel_size_m;
        const int64_t c = static_cast<int64_t>(std::floor(u + 1e-9));
        cell_of_[a][size_t(i)] = c >= 0 && c <= mask.cells[a] ? std::min(c, mask.cells[a] - 1) : -1;
      }
    }
  }

  // g: lattice point index z * nx*ny + y * nx + x.
  bool needed(int64_t g) const {
    const int64_t n = lat_.layer_size();
    const int64_t cx = cell_of_[0][size_t(g % lat_.nx)];
    const int64_t cy = cell_of_[1][size_t((g % n) / lat_.nx)];
    const int64_t cz = cell_of_[2][size_t(g / n)];
    if (cx < 0 || cy < 0 || cz < 0) return false;
    return mask_.flags[size_t((cx * mask_.cells[1] + cy) * mask_.cells[2] + cz)] != 0;
  }

 private:
  const Lattice& lat_;
  const CellMask& mask_;
  std::vector<int64_t> cell_of_[3];
};

}  // namespace

MarchingCubesConfig MarchingCubesConfig::from_json(const Json& j, const std::string& path) {
  MarchingCubesConfig c;
  ConfigReader r(j, path);
  r.get("voxel_size_m", c.voxel_size_m);
  r.get("chunk_vertices", c.chunk_vertices);
  r.get("iso", c.iso);
  r.get("compute_normals", c.compute_normals);
  r.finish();
  c.validate(path);
  return c;
}

Json MarchingCubesConfig::to_json() const {
  return Json{{"voxel_size_m", voxel_size_m},
              {"chunk_vertices", chunk_vertices},
              {"iso", iso},
              {"compute_normals", compute_normals}};
}

void MarchingCubesConfig::validate(const std::string& path) const {
  const std::string p = path.empty() ? "" : path + ".";
  config_require(std::isfinite(voxel_size_m) && voxel_size_m > 0, p + "voxel_size_m",
                 "must be > 0", voxel_size_m);
  config_require(chunk_vertices > 0, p + "chunk_vertices", "must be > 0", chunk_vertices);
  config_require(std::isfinite(iso), p + "iso", "must be finite", iso);
}

TriangleMesh extract_mesh(const SdfFunction& sdf_fn, const Eigen::Vector3d& bounds_min,
                          const Eigen::Vector3d& bounds_max, const MarchingCubesConfig& config,
                          const CellMask* cells) {
  config.validate("marching_cubes");
  TORCH_CHECK(sdf_fn, "extract_mesh: empty SDF function");
  TORCH_CHECK(bounds_min.allFinite() && bounds_max.allFinite() &&
                  (bounds_max.array() > bounds_min.array()).all(),
              "extract_mesh: bounds must be finite with max > min");
  Lattice lat;
  lat.origin = bounds_min;
  lat.voxel = config.voxel_size_m;
  int64_t dims[3];
  for (int k = 0; k < 3; ++k) {
    const double n_cells = (bounds_max[k] - bounds_min[k]) / config.voxel_size_m;
    dims[k] = static_cast<int64_t>(std::ceil(n_cells - 1e-9)) + 1;
  }
  lat.nx = dims[0];
  lat.ny = dims[1];
  lat.nz = dims[2];
  const int64_t n = lat.layer_size();
  const int64_t chunk = config.chunk_vertices;
  const std::unique_ptr<LatticeNeed> need = cells ? std::make_unique<LatticeNeed>(lat, *cells) : nullptr;

  // Decodes the lattice points sel[0..k) (indices >= b) into sp/ok, which
  // hold the values of lattice points b, b+1, ...
  const auto eval_points = [&](const int64_t* sel, size_t count, int64_t b, float* sp, uint8_t* ok) {
    const int64_t k = static_cast<int64_t>(count);
    auto points = torch::empty({k, 3}, torch::kFloat32);
    float* p = points.data_ptr<float>();
    at::parallel_for(0, k, 4096, [&](int64_t i0, int64_t i1) {
      for (int64_t i = i0; i < i1; ++i) {
        const int64_t g = sel[i], z = g / n, y = (g % n) / lat.nx, x = g % lat.nx;
        p[3 * i] = static_cast<float>(lat.origin[0] + x * lat.voxel);
        p[3 * i + 1] = static_cast<float>(lat.origin[1] + y * lat.voxel);
        p[3 * i + 2] = static_cast<float>(lat.origin[2] + z * lat.voxel);
      }
    });
    SdfBatch out = sdf_fn(points);
    TORCH_CHECK(out.sdf.defined() && out.sdf.numel() == k, "extract_mesh: SDF function returned ",
                out.sdf.defined() ? shape_string(out.sdf) : "undefined", " for ", k, " points");
    auto s = out.sdf.reshape({k}).to(torch::kCPU, torch::kFloat32).contiguous();
    const float* sv = s.data_ptr<float>();
    torch::Tensor v;
    if (out.valid.defined()) {
      TORCH_CHECK(out.valid.numel() == k, "extract_mesh: valid mask has ", shape_string(out.valid),
                  ", expected ", k, " elements");
      v = out.valid.reshape({k}).to(torch::kCPU, torch::kBool).contiguous();
    }
    const bool* vp = v.defined() ? v.data_ptr<bool>() : nullptr;
    for (int64_t i = 0; i < k; ++i) {
      const int64_t o = sel[i] - b;
      sp[o] = sv[i];
      ok[o] = (!vp || vp[i]) && std::isfinite(sv[i]) ? 1 : 0;
    }
  };

  // Evaluates the needed points of layers [z0, z1) in batches of at most
  // `chunk` lattice points; the others are invalid.
  LayerFill fill = [&](int64_t z0, int64_t z1, float* sdf_out, uint8_t* valid_out) {
    const int64_t begin = z0 * n, end = z1 * n;
    std::vector<int64_t> sel;
    std::vector<uint8_t> needed;
    for (int64_t b = begin; b < end; b += chunk) {
      const int64_t m = std::min(chunk, end - b);
      float* sp = sdf_out + (b - begin);
      uint8_t* ok = valid_out + (b - begin);
      needed.assign(size_t(m), 1);
      if (need) {
        at::parallel_for(0, m, 16384, [&](int64_t i0, int64_t i1) {
          for (int64_t i = i0; i < i1; ++i) needed[size_t(i)] = need->needed(b + i) ? 1 : 0;
        });
      }
      sel.clear();
      for (int64_t i = 0; i < m; ++i) {
        if (needed[size_t(i)]) sel.push_back(b + i);
      }
      std::fill_n(sp, m, 1.0f);
      std::fill_n(ok, m, uint8_t{0});
      for (size_t s0 = 0; s0 < sel.size(); s0 += kEvalBatch) {
        eval_points(sel.data() + s0, std::min(sel.size() - s0, kEvalBatch), b, sp, ok);
      }
    }
  };
  const int64_t layers_per_fill = std::max<int64_t>(1, chunk / n);
  return march(lat, fill, layers_per_fill, config.iso, config.compute_normals);
}

TriangleMesh extract_mesh_from_volume(const torch::Tensor& sdf, const torch::Tensor& valid,
                                      const Eigen::Vector3d& origin, double voxel_size_m,
                                      double iso, bool compute_normals) {
  check_tensor(sdf, "sdf", {-1, -1, -1}, torch::kFloat32);
  if (valid.defined()) {
    check_tensor(valid, "valid", {sdf.size(0), sdf.size(1), sdf.size(2)}, torch::kBool);
  }
  TORCH_CHECK(voxel_size_m > 0, "extract_mesh_from_volume: voxel_size_m must be > 0");
  Lattice lat;
  lat.origin = origin;
  lat.voxel = voxel_size_m;
  lat.nx = sdf.size(0);
  lat.ny = sdf.size(1);
  lat.nz = sdf.size(2);
  // z-major copies so that one lattice layer is contiguous.
  const auto s = sdf.cpu().permute({2, 1, 0}).contiguous();
  const auto v = valid.defined() ? valid.cpu().permute({2, 1, 0}).contiguous()
                                 : torch::ones_like(s, torch::kBool);
  const int64_t n = lat.layer_size();
  LayerFill fill = [&](int64_t z0, int64_t z1, float* sdf_out, uint8_t* valid_out) {
    const float* sp = s.data_ptr<float>() + z0 * n;
    const bool* vp = v.data_ptr<bool>() + z0 * n;
    for (int64_t i = 0; i < (z1 - z0) * n; ++i) {
      sdf_out[i] = sp[i];
      valid_out[i] = vp[i] && std::isfinite(sp[i]);
    }
  };
  return march(lat, fill, lat.nz, iso, compute_normals);
}

}  // namespace higs
