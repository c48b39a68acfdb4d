#include "core/viz/mesh_render.h"

#include <ATen/Parallel.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <memory>

#include "core/geometry/eigen_bridge.h"
#include "core/mesh/mesh_ops.h"

namespace higs {
namespace {

constexpr uint64_t kEmpty = ~uint64_t{0};
constexpr int64_t kFacesPerTask = 4096;

// Positive floats compare like their bit patterns, so (depth bits, face)
// packed in one integer orders by depth first and breaks ties by face index.
inline uint64_t pack(float z, uint32_t face) {
  uint32_t bits;
  std::memcpy(&bits, &z, sizeof(bits));
  return (static_cast<uint64_t>(bits) << 32) | face;
}

inline float unpack_depth(uint64_t key) {
  const uint32_t bits = static_cast<uint32_t>(key >> 32);
  float z;
  std::memcpy(&z, &bits, sizeof(z));
  return z;
}

inline void atomic_min(std::atomic<uint64_t>& slot, uint64_t value) {
  uint64_t cur = slot.load(std::memory_order_relaxed);
  while (value < cur && !slot.compare_exchange_weak(cur, value, std::memory_order_relaxed)) {
  }
}

// Edge function: twice the signed area of (a, b, p) in pixel coordinates.
inline double edge(double au, double av, double bu, double bv, double pu, double pv) {
  return (bu - au) * (pv - av) - (bv - av) * (pu - au);
}

struct Screen {
  double u[3], v[3];
  float z[3];
};

// Projects face f into the image; false when a vertex is closer than near_m.
inline bool project_face(const float* P, const int64_t* F, int64_t f, const PinholeCamera& cam,
                         float near_m, Screen& s) {
  for (int k = 0; k < 3; ++k) {
    const float* p = P + 3 * F[3 * f + k];
    if (!(p[2] >= near_m)) return false;
    s.u[k] = cam.fx * p[0] / p[2] + cam.cx;
    s.v[k] = cam.fy * p[1] / p[2] + cam.cy;
    s.z[k] = p[2];
  }
  return true;
}

// True when face f's normal (b - a) x (c - a) points away from the camera
// (the camera sits at the origin of P's frame).
inline bool facing_away(const float* P, const int64_t* F, int64_t f) {
  const Eigen::Map<const Eigen::Vector3f> a(P + 3 * F[3 * f]), b(P + 3 * F[3 * f + 1]),
      c(P + 3 * F[3 * f + 2]);
  return (b - a).cross(c - a).dot(a) >= 0.f;
}

// Rasterises every face into the packed z-buffer (pixel centres at integer
// coordinates, both orientations, depth interpolated as 1/z in screen space).
void rasterize(const float* P, const int64_t* F, int64_t num_faces, const PinholeCamera& cam,
               float near_m, bool cull_back, std::atomic<uint64_t>* zbuf) {
  const int w = cam.width, h = cam.height;
  at::parallel_for(0, num_faces, kFacesPerTask, [&](int64_t f0, int64_t f1) {
    Screen s;
    for (int64_t f = f0; f < f1; ++f) {
      if (!project_face(P, F, f, cam, near_m, s)) continue;
      if (cull_back && facing_away(P, F, f)) continue;
      const double area = edge(s.u[0], s.v[0], s.u[1], s.v[1], s.u[2], s.v[2]);
      if (!(std::abs(area) > 1e-12)) continue;
      const int x0 = std::max(0, static_cast<int>(std::ceil(std::min({s.u[0], s.u[1], s.u[2]}))));
      const int x1 = std::min(w - 1, static_cast<int>(std::floor(std::max({s.u[0], s.u[1], s.u[2]}))));
      const int y0 = std::max(0, static_cast<int>(std::ceil(std::min({s.v[0], s.v[1], s.v[2]}))));
      const int y1 = std::min(h - 1, static_cast<int>(std::floor(std::max({s.v[0], s.v[1], s.v[2]}))));
      if (x0 > x1 || y0 > y1) continue;
      const double sign = area > 0 ? 1.0 : -1.0, inv_area = 1.0 / area;
      for (int y = y0; y <= y1; ++y) {
        for (int x = x0; x <= x1; ++x) {
          const double w0 = edge(s.u[1], s.v[1], s.u[2], s.v[2], x, y);
          const double w1 = edge(s.u[2], s.v[2], s.u[0], s.v[0], x, y);
          const double w2 = area - w0 - w1;
          if (sign * w0 < 0 || sign * w1 < 0 || sign * w2 < 0) continue;
          const double inv_z = (w0 / s.z[0] + w1 / s.z[1] + w2 / s.z[2]) * inv_area;
          atomic_min(zbuf[static_cast<int64_t>(y) * w + x],
                     pack(static_cast<float>(1.0 / inv_z), static_cast<uint32_t>(f)));
        }
      }
    }
  });
}

Eigen::Vector3d rgb_vector(const std::vector<double>& v) { return {v[0], v[1], v[2]}; }

// What the shading of one visible pixel needs (camera-frame geometry).
struct Shading {
  const float* P;          // [V,3] vertices
  const int64_t* F;        // [F,3] faces
  const uint8_t* colors;   // [V,3] or null
  const float* normals;    // [V,3] or null (then flat shading)
  const PinholeCamera& cam;
  const MeshRenderConfig& config;
};

// Colour (RGB, 0..255) of pixel (x, y) showing face fi: Lambert terms of
// the headlight and the key light on the face (or interpolated) normal
// turned towards the camera, times the (interpolated) albedo.
Eigen::Vector3d shade_pixel(const Shading& sh, int64_t fi, int x, int y) {
  const float* P = sh.P;
  const int64_t* F = sh.F;
  const PinholeCamera& cam = sh.cam;
  // Perspective-correct barycentric weights of the pixel centre.
  double bary[3] = {1.0 / 3, 1.0 / 3, 1.0 / 3};
  Screen s{};
  if ((sh.colors || sh.normals) && project_face(P, F, fi, cam, 0.0f, s)) {
    const double w0 = edge(s.u[1], s.v[1], s.u[2], s.v[2], x, y) / s.z[0];
    const double w1 = edge(s.u[2], s.v[2], s.u[0], s.v[0], x, y) / s.z[1];
    const double w2 = edge(s.u[0], s.v[0], s.u[1], s.v[1], x, y) / s.z[2];
    const double sum = w0 + w1 + w2;
    if (std::abs(sum) > 0) {
      bary[0] = w0 / sum, bary[1] = w1 / sum, bary[2] = w2 / sum;
    }
  }
  Eigen::Vector3d nrm = Eigen::Vector3d::Zero();
  if (sh.normals) {
    for (int k = 0; k < 3; ++k) {
      nrm += bary[k] * Eigen::Map<const Eigen::Vector3f>(sh.normals + 3 * F[3 * fi + k]).cast<double>();
    }
  }
  if (!(nrm.norm() > 1e-9)) {
    const Eigen::Map<const Eigen::Vector3f> a(P + 3 * F[3 * fi]), b(P + 3 * F[3 * fi + 1]),
        c(P + 3 * F[3 * fi + 2]);
    nrm = (b - a).cross(c - a).cast<double>();
  }
  nrm.normalize();
  const Eigen::Vector3d ray =
      Eigen::Vector3d((x - cam.cx) / cam.fx, (y - cam.cy) / cam.fy, 1.0).normalized();
  if (nrm.dot(ray) > 0) nrm = -nrm;  // the side facing the camera
  static const Eigen::Vector3d key_dir = Eigen::Vector3d(-0.45, -0.75, -0.5).normalized();
  const MeshRenderConfig& c = sh.config;
  const double shade = std::min(
      1.0, c.ambient + c.headlight * -nrm.dot(ray) + c.key_light * std::max(0.0, nrm.dot(key_dir)));
  Eigen::Vector3d albedo = rgb_vector(c.base_rgb);
  if (sh.colors) {
    albedo.setZero();
    for (int k = 0; k < 3; ++k) {
      const uint8_t* ck = sh.colors + 3 * F[3 * fi + k];
      albedo += bary[k] * Eigen::Vector3d(ck[0], ck[1], ck[2]) / 255.0;
    }
  }
  return albedo * shade * 255.0;
}

}  // namespace

MeshRenderConfig MeshRenderConfig::from_json(const Json& j, const std::string& path) {
  MeshRenderConfig c;
  ConfigReader r(j, path);
  r.get("width", c.width);
  r.get("height", c.height);
  r.get("hfov_deg", c.hfov_deg);
  r.get("near_m", c.near_m);
  r.get("ambient", c.ambient);
  r.get("headlight", c.headlight);
  r.get("key_light", c.key_light);
  r.get("vertex_colors", c.vertex_colors);
  r.get("cull_back_faces", c.cull_back_faces);
  r.get("smooth_normals", c.smooth_normals);
  r.get("base_rgb", c.base_rgb);
  r.get("background_rgb", c.background_rgb);
  r.finish();
  c.validate(path);
  return c;
}

Json MeshRenderConfig::to_json() const {
  return Json{{"width", width},         {"height", height},       {"hfov_deg", hfov_deg},
              {"near_m", near_m},       {"ambient", ambient},     {"headlight", headlight},
              {"key_light", key_light}, {"vertex_colors", vertex_colors},
              {"cull_back_faces", cull_back_faces}, {"smooth_normals", smooth_normals},
              {"base_rgb", base_rgb},   {"background_rgb", background_rgb}};
}

void MeshRenderConfig::validate(const std::string& path) const {
  const std::string p = path.empty() ? "" : path + ".";
  config_require(width > 0 && width <= 16384, p + "width", "must be in [1, 16384]", width);
  config_require(height > 0 && height <= 16384, p + "height", "must be in [1, 16384]", height);
  config_require(hfov_deg > 1 && hfov_deg < 179, p + "hfov_deg", "must be in (1, 179)", hfov_deg);
  config_require(near_m > 0 && std::isfinite(near_m), p + "near_m", "must be > 0", near_m);
  const std::initializer_list<std::pair<const char*, double>> weights = {
      {"ambient", ambient}, {"headlight", headlight}, {"key_light", key_light}};
  for (const auto& [key, v] : weights) {
    config_require(v >= 0 && v <= 1, p + key, "must be in [0, 1]", v);
  }
  const std::initializer_list<std::pair<const char*, const std::vector<double>*>> colours = {
      {"base_rgb", &base_rgb}, {"background_rgb", &background_rgb}};
  for (const auto& [key, v] : colours) {
    bool ok = v->size() == 3;
    for (double x : *v) ok = ok && x >= 0 && x <= 1;
    config_require(ok, p + key, "must be 3 values in [0, 1]", *v);
  }
}

PinholeCamera MeshRenderConfig::camera() const {
  return PinholeCamera::from_fov(width, height, hfov_deg);
}

MeshRender render_mesh(const TriangleMesh& mesh, const PinholeCamera& cam,
                       const Eigen::Matrix4d& T_world_cam, const MeshRenderConfig& config) {
  config.validate("render");
  cam.validate("render camera");
  check_mesh(mesh, "render mesh");
  TORCH_CHECK(mesh.num_faces() < static_cast<int64_t>(UINT32_MAX),
              "render_mesh: too many faces (", mesh.num_faces(), ")");
  TORCH_CHECK(is_rigid(T_world_cam, 1e-4), "render_mesh: T_world_cam is not a rigid transform");
  torch::NoGradGuard no_grad;
  const int w = cam.width, h = cam.height;
  const int64_t n = static_cast<int64_t>(w) * h;

  // Vertices into the camera frame: p_cam = R^T (p - t), as rows: (p - t) R.
  const Eigen::Matrix3d R = T_world_cam.topLeftCorner<3, 3>();
  const torch::Tensor t = to_tensor(Eigen::Matrix4d(T_world_cam)).slice(0, 0, 3).select(1, 3);
  const torch::Tensor P =
      torch::matmul(mesh.vertices.to(torch::kFloat64) - t.view({1, 3}), to_tensor(R))
          .to(torch::kFloat32)
          .contiguous();
  const torch::Tensor faces = mesh.faces.contiguous();
  const float* p = P.data_ptr<float>();
  const int64_t* f = faces.data_ptr<int64_t>();

  std::unique_ptr<std::atomic<uint64_t>[]> zbuf(new std::atomic<uint64_t>[n]);
  for (int64_t i = 0; i < n; ++i) zbuf[i].store(kEmpty, std::memory_order_relaxed);
  rasterize(p, f, mesh.num_faces(), cam, static_cast<float>(config.near_m),
            config.cull_back_faces, zbuf.get());

  const bool use_colors = config.vertex_colors && mesh.colors.defined();
  const torch::Tensor colors = use_colors ? mesh.colors.contiguous() : torch::Tensor();
  const bool use_normals = config.smooth_normals && mesh.normals.defined();
  const torch::Tensor normals =  // rotated into the camera frame like the vertices
      use_normals ? torch::matmul(mesh.normals.to(torch::kFloat64), to_tensor(R)).to(torch::kFloat32).contiguous()
                  : torch::Tensor();
  Shading sh{p, f, use_colors ? colors.data_ptr<uint8_t>() : nullptr,
             use_normals ? normals.data_ptr<float>() : nullptr, cam, config};
  const Eigen::Vector3d bg = rgb_vector(config.background_rgb) * 255.0;

  MeshRender out;
  out.image = cv::Mat(h, w, CV_8UC3);
  out.depth = torch::zeros({h, w}, torch::kFloat32);
  out.face = torch::full({h, w}, -1, torch::kInt64);
  float* depth = out.depth.data_ptr<float>();
  int64_t* face_id = out.face.data_ptr<int64_t>();
  at::parallel_for(0, h, 8, [&](int64_t y0, int64_t y1) {
    for (int64_t y = y0; y < y1; ++y) {
      auto* row = out.image.ptr<cv::Vec3b>(static_cast<int>(y));
      for (int x = 0; x < w; ++x) {
        const int64_t i = y * w + x;
        const uint64_t key = zbuf[i].load(std::memory_order_relaxed);
        Eigen::Vector3d rgb = bg;
        if (key != kEmpty) {
          const int64_t fi = static_cast<int64_t>(key & 0xffffffffu);
          depth[i] = unpack_depth(key);
          face_id[i] = fi;
          rgb = shade_pixel(sh, fi, x, static_cast<int>(y));
        }
        row[x] = cv::Vec3b(cv::saturate_cast<uchar>(rgb.z()), cv::saturate_cast<uchar>(rgb.y()),
                           cv::saturate_cast<uchar>(rgb.x()));
      }
    }
  });
  return out;
}

}  // namespace higs
