// PLY writer (see ply_io.h for the layout written).
#include <charconv>
#include <cstring>
#include <limits>
#include <string>

#include "core/base/error.h"
#include "core/base/file_util.h"
#include "core/mesh/mesh_ops.h"
#include "core/io/ply_io.h"
#include "core/base/tensor_check.h"

namespace higs {
namespace {

constexpr bool kHostLittleEndian = __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;

class BodyWriter {
 public:
  BodyWriter(std::string& out, PlyFormat format) : out_(out), format_(format) {}

  void f32(float v) {
    if (format_ == PlyFormat::kAscii) {
      char buf[32];
      // Shortest representation that reads back to the same float.
      auto r = std::to_chars(buf, buf + sizeof(buf), v);
      text(buf, r.ptr);
    } else {
      raw(&v, 4);
    }
  }
  void u8(uint8_t v) {
    if (format_ == PlyFormat::kAscii) {
      integer(v);
    } else {
      out_.push_back(static_cast<char>(v));
    }
  }
  void i32(int32_t v) {
    if (format_ == PlyFormat::kAscii) {
      integer(v);
    } else {
      raw(&v, 4);
    }
  }
  void end_line() {
    if (format_ == PlyFormat::kAscii) out_.back() = '\n';
  }

 private:
  void integer(int64_t v) {
    char buf[24];
    auto r = std::to_chars(buf, buf + sizeof(buf), v);
    text(buf, r.ptr);
  }
  void text(const char* b, const char* e) {
    out_.append(b, e);
    out_.push_back(' ');
  }
  void raw(const void* p, size_t n) {
    char b[8];
    std::memcpy(b, p, n);
    const bool want_little = format_ == PlyFormat::kBinaryLittleEndian;
    if (want_little != kHostLittleEndian) {
      for (size_t i = 0; i < n / 2; ++i) std::swap(b[i], b[n - 1 - i]);
    }
    out_.append(b, n);
  }
  std::string& out_;
  PlyFormat format_;
};

const char* format_name(PlyFormat f) {
  switch (f) {
    case PlyFormat::kAscii: return "ascii";
    case PlyFormat::kBinaryLittleEndian: return "binary_little_endian";
    case PlyFormat::kBinaryBigEndian: return "binary_big_endian";
  }
  return "ascii";
}

std::string encode(const TriangleMesh& mesh, const PlyWriteOptions& opt) {
  const int64_t nv = mesh.num_vertices();
  const bool has_faces = mesh.faces.defined();
  const bool normals = opt.write_normals && mesh.normals.defined();
  const bool colors = opt.write_colors && mesh.colors.defined();
  std::string out = "ply\nformat " + std::string(format_name(opt.format)) + " 1.0\n";
  if (!opt.comment.empty()) out += "comment " + opt.comment + "\n";
  out += "element vertex " + std::to_string(nv) + "\n";
  out += "property float x\nproperty float y\nproperty float z\n";
  if (normals) out += "property float nx\nproperty float ny\nproperty float nz\n";
  if (colors) out += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (has_faces) {
    out += "element face " + std::to_string(mesh.num_faces()) + "\n";
    out += "property list uchar int vertex_indices\n";
  }
  out += "end_header\n";

  const auto v = mesh.vertices.contiguous();
  const auto n = normals ? mesh.normals.contiguous() : torch::Tensor();
  const auto c = colors ? mesh.colors.contiguous() : torch::Tensor();
  const float* vp = v.data_ptr<float>();
  const float* np = normals ? n.data_ptr<float>() : nullptr;
  const uint8_t* cp = colors ? c.data_ptr<uint8_t>() : nullptr;
  const size_t per_vertex = opt.format == PlyFormat::kAscii ? 40 : 12;
  out.reserve(out.size() + nv * per_vertex * (normals ? 2 : 1) + mesh.num_faces() * 13);
  BodyWriter w(out, opt.format);
  for (int64_t i = 0; i < nv; ++i) {
    for (int k = 0; k < 3; ++k) w.f32(vp[3 * i + k]);
    if (np) for (int k = 0; k < 3; ++k) w.f32(np[3 * i + k]);
    if (cp) for (int k = 0; k < 3; ++k) w.u8(cp[3 * i + k]);
    w.end_line();
  }
  if (has_faces && mesh.num_faces() > 0) {
    const auto f = mesh.faces.contiguous();
    const int64_t* fp = f.data_ptr<int64_t>();
    for (int64_t i = 0; i < mesh.num_faces(); ++i) {
      w.u8(3);
      for (int k = 0; k < 3; ++k) w.i32(static_cast<int32_t>(fp[3 * i + k]));
      w.end_line();
    }
  }
  return out;
}

}  // namespace

void write_ply(const std::string& path, const TriangleMesh& mesh, const PlyWriteOptions& options) {
  check_mesh(mesh, "write_ply mesh");
  if (mesh.num_vertices() > std::numeric_limits<int32_t>::max()) {
    throw Error("PLY file '" + path + "': " + std::to_string(mesh.num_vertices()) +
                " vertices do not fit the int vertex_indices of the face list");
  }
  TriangleMesh cpu = mesh;
  cpu.vertices = mesh.vertices.cpu();
  if (mesh.faces.defined()) cpu.faces = mesh.faces.cpu();
  if (mesh.colors.defined()) cpu.colors = mesh.colors.cpu();
  if (mesh.normals.defined()) cpu.normals = mesh.normals.cpu();
  write_file_atomic(path, encode(cpu, options));
}

void write_point_cloud_ply(const std::string& path, const torch::Tensor& points,
                           const torch::Tensor& colors, const torch::Tensor& normals,
                           const PlyWriteOptions& options) {
  TriangleMesh cloud;
  cloud.vertices = points;
  cloud.colors = colors;
  cloud.normals = normals;
  write_ply(path, cloud, options);
}

}  // namespace higs
