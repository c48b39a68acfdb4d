#include "core/dataset_ply.h"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <vector>

#include "core/error.h"
#include "core/file_util.h"
#include "core/tensor_check.h"

namespace higs {
namespace {

enum class Type { kI8, kU8, kI16, kU16, kI32, kU32, kF32, kF64 };

struct Property {
  std::string name;
  Type type = Type::kF32;
  bool is_list = false;
  Type count_type = Type::kU8;
};

struct Element {
  std::string name;
  int64_t count = 0;
  std::vector<Property> props;
};

enum class Format { kAscii, kLittle, kBig };

Type parse_type(const std::string& s, const std::string& path) {
  if (s == "char" || s == "int8") return Type::kI8;
  if (s == "uchar" || s == "uint8") return Type::kU8;
  if (s == "short" || s == "int16") return Type::kI16;
  if (s == "ushort" || s == "uint16") return Type::kU16;
  if (s == "int" || s == "int32") return Type::kI32;
  if (s == "uint" || s == "uint32") return Type::kU32;
  if (s == "float" || s == "float32") return Type::kF32;
  if (s == "double" || s == "float64") return Type::kF64;
  throw Error("PLY '" + path + "': unknown property type '" + s + "'");
}

size_t type_size(Type t) {
  switch (t) {
    case Type::kI8: case Type::kU8: return 1;
    case Type::kI16: case Type::kU16: return 2;
    case Type::kI32: case Type::kU32: case Type::kF32: return 4;
    case Type::kF64: return 8;
  }
  return 0;
}

template <class T>
T load(const char* p, bool swap) {
  char b[sizeof(T)];
  std::memcpy(b, p, sizeof(T));
  if (swap) std::reverse(b, b + sizeof(T));
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

// Reads one value from the body; `pos` advances. Binary or ASCII.
class BodyReader {
 public:
  BodyReader(const std::string& bytes, size_t pos, Format f, std::string path)
      : bytes_(bytes), pos_(pos), format_(f), path_(std::move(path)) {
    if (f == Format::kAscii) ascii_.str(bytes.substr(pos));
  }
  double value(Type t) {
    if (format_ == Format::kAscii) {
      double v;
      if (!(ascii_ >> v)) throw Error("PLY '" + path_ + "': body ends early or is malformed");
      return v;
    }
    const size_t n = type_size(t);
    if (pos_ + n > bytes_.size()) throw Error("PLY '" + path_ + "': body is truncated");
    const char* p = bytes_.data() + pos_;
    pos_ += n;
    const bool swap = format_ == Format::kBig;
    switch (t) {
      case Type::kI8: return static_cast<int8_t>(*p);
      case Type::kU8: return static_cast<uint8_t>(*p);
      case Type::kI16: return load<int16_t>(p, swap);
      case Type::kU16: return load<uint16_t>(p, swap);
      case Type::kI32: return load<int32_t>(p, swap);
      case Type::kU32: return load<uint32_t>(p, swap);
      case Type::kF32: return load<float>(p, swap);
      case Type::kF64: return load<double>(p, swap);
    }
    return 0.0;
  }

 private:
  const std::string& bytes_;
  size_t pos_;
  Format format_;
  std::string path_;
  std::istringstream ascii_;
};

int find_prop(const Element& e, std::initializer_list<const char*> names) {
  for (const char* n : names) {
    for (size_t k = 0; k < e.props.size(); ++k) {
      if (!e.props[k].is_list && e.props[k].name == n) return static_cast<int>(k);
    }
  }
  return -1;
}

}  // namespace

PlyData read_ply(const std::string& path, bool with_faces) {
  if (!std::filesystem::exists(path)) throw Error("PLY file '" + path + "' does not exist");
  const std::string bytes = read_file(path);
  const size_t end = bytes.find("end_header");
  if (bytes.compare(0, 3, "ply") != 0 || end == std::string::npos) {
    throw Error("'" + path + "' is not a PLY file (no 'ply' magic or 'end_header')");
  }
  size_t body = bytes.find('\n', end);
  body = body == std::string::npos ? bytes.size() : body + 1;

  std::istringstream header(bytes.substr(0, end));
  std::string line;
  Format format = Format::kAscii;
  std::vector<Element> elements;
  while (std::getline(header, line)) {
    std::istringstream ls(line);
    std::string kw;
    ls >> kw;
    if (kw == "format") {
      std::string f;
      ls >> f;
      if (f == "ascii") format = Format::kAscii;
      else if (f == "binary_little_endian") format = Format::kLittle;
      else if (f == "binary_big_endian") format = Format::kBig;
      else throw Error("PLY '" + path + "': unknown format '" + f + "'");
    } else if (kw == "element") {
      Element e;
      ls >> e.name >> e.count;
      if (!ls || e.count < 0) throw Error("PLY '" + path + "': bad element line '" + line + "'");
      elements.push_back(e);
    } else if (kw == "property") {
      if (elements.empty()) throw Error("PLY '" + path + "': property before any element");
      Property p;
      std::string t;
      ls >> t;
      if (t == "list") {
        std::string ct, it;
        ls >> ct >> it >> p.name;
        p.is_list = true;
        p.count_type = parse_type(ct, path);
        p.type = parse_type(it, path);
      } else {
        p.type = parse_type(t, path);
        ls >> p.name;
      }
      elements.back().props.push_back(p);
    }
  }

  PlyData out;
  BodyReader reader(bytes, body, format, path);
  bool have_vertices = false;
  std::vector<double> row;
  for (const Element& e : elements) {
    if (e.name == "vertex") {
      const int ix = find_prop(e, {"x"}), iy = find_prop(e, {"y"}), iz = find_prop(e, {"z"});
      if (ix < 0 || iy < 0 || iz < 0) throw Error("PLY '" + path + "': vertices lack x/y/z");
      const int ii = find_prop(e, {"intensity", "scalar_intensity", "reflectance"});
      const int ir = find_prop(e, {"red"}), ig = find_prop(e, {"green"}),
                ib = find_prop(e, {"blue"});
      const bool color = ir >= 0 && ig >= 0 && ib >= 0;
      out.points = torch::empty({e.count, 3}, torch::kFloat32);
      float* P = out.points.data_ptr<float>();
      float* I = nullptr;
      uint8_t* C = nullptr;
      if (ii >= 0) I = (out.intensity = torch::empty({e.count}, torch::kFloat32)).data_ptr<float>();
      if (color) C = (out.colors = torch::empty({e.count, 3}, torch::kUInt8)).data_ptr<uint8_t>();
      row.resize(e.props.size());
      for (int64_t v = 0; v < e.count; ++v) {
        for (size_t k = 0; k < e.props.size(); ++k) {
          if (e.props[k].is_list) {
            const int64_t n = static_cast<int64_t>(reader.value(e.props[k].count_type));
            for (int64_t m = 0; m < n; ++m) reader.value(e.props[k].type);
          } else {
            row[k] = reader.value(e.props[k].type);
          }
        }
        P[3 * v] = static_cast<float>(row[ix]);
        P[3 * v + 1] = static_cast<float>(row[iy]);
        P[3 * v + 2] = static_cast<float>(row[iz]);
        if (I) I[v] = static_cast<float>(row[ii]);
        if (C) {
          C[3 * v] = static_cast<uint8_t>(row[ir]);
          C[3 * v + 1] = static_cast<uint8_t>(row[ig]);
          C[3 * v + 2] = static_cast<uint8_t>(row[ib]);
        }
      }
      have_vertices = true;
    } else if (e.name == "face" && with_faces) {
      std::vector<int64_t> tri;
      tri.reserve(static_cast<size_t>(e.count) * 3);
      for (int64_t f = 0; f < e.count; ++f) {
        for (const Property& p : e.props) {
          if (!p.is_list) {
            reader.value(p.type);
            continue;
          }
          const int64_t n = static_cast<int64_t>(reader.value(p.count_type));
          std::vector<int64_t> idx(static_cast<size_t>(std::max<int64_t>(n, 0)));
          for (auto& x : idx) x = static_cast<int64_t>(reader.value(p.type));
          if (p.name != "vertex_indices" && p.name != "vertex_index") continue;
          for (int64_t m = 1; m + 1 < n; ++m) {  // fan triangulation
            tri.insert(tri.end(), {idx[0], idx[static_cast<size_t>(m)],
                                   idx[static_cast<size_t>(m + 1)]});
          }
        }
      }
      out.faces = torch::tensor(tri, torch::kInt64).reshape({-1, 3});
    } else {
      if (have_vertices && !with_faces) break;  // nothing after this is needed
      for (int64_t r = 0; r < e.count; ++r) {
        for (const Property& p : e.props) {
          const int64_t n = p.is_list ? static_cast<int64_t>(reader.value(p.count_type)) : 1;
          for (int64_t m = 0; m < n; ++m) reader.value(p.type);
        }
      }
    }
  }
  if (!have_vertices) throw Error("PLY '" + path + "' has no vertex element");
  if (out.faces.defined() && out.faces.numel() > 0) {
    const int64_t lo = out.faces.min().item<int64_t>(), hi = out.faces.max().item<int64_t>();
    if (lo < 0 || hi >= out.points.size(0)) {
      throw Error("PLY '" + path + "': face index " + std::to_string(lo < 0 ? lo : hi) +
                  " out of range for " + std::to_string(out.points.size(0)) + " vertices");
    }
  }
  return out;
}

}  // namespace higs

namespace higs {

void write_ply(const std::string& path, const TriangleMesh& mesh) {
  check_tensor(mesh.vertices, "mesh.vertices", {-1, 3}, torch::kFloat32);
  const int64_t nv = mesh.num_vertices(), nf = mesh.num_faces();
  const bool color = mesh.colors.defined() && mesh.colors.numel() > 0;
  if (color) check_tensor(mesh.colors, "mesh.colors", {nv, 3}, torch::kUInt8);
  if (nf > 0) check_tensor(mesh.faces, "mesh.faces", {-1, 3}, torch::kInt64);
  std::ostringstream h;
  h << "ply\nformat binary_little_endian 1.0\nelement vertex " << nv
    << "\nproperty float x\nproperty float y\nproperty float z\n";
  if (color) h << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  h << "element face " << nf << "\nproperty list uchar int vertex_indices\nend_header\n";
  std::string out = h.str();
  const auto v = mesh.vertices.cpu().contiguous();
  const float* V = v.data_ptr<float>();
  torch::Tensor c = color ? mesh.colors.cpu().contiguous() : torch::Tensor();
  const uint8_t* C = color ? c.data_ptr<uint8_t>() : nullptr;
  out.reserve(out.size() + static_cast<size_t>(nv) * 15 + static_cast<size_t>(nf) * 13);
  for (int64_t i = 0; i < nv; ++i) {  // host byte order is little-endian here
    out.append(reinterpret_cast<const char*>(V + 3 * i), 12);
    if (C) out.append(reinterpret_cast<const char*>(C + 3 * i), 3);
  }
  if (nf > 0) {
    const auto f = mesh.faces.to(torch::kInt32).cpu().contiguous();
    const int32_t* F = f.data_ptr<int32_t>();
    for (int64_t i = 0; i < nf; ++i) {
      out.push_back(static_cast<char>(3));
      out.append(reinterpret_cast<const char*>(F + 3 * i), 12);
    }
  }
  write_file_atomic(path, out);
}

TriangleMesh read_ply_mesh(const std::string& path) {
  PlyData d = read_ply(path, true);
  TriangleMesh m;
  m.vertices = d.points;
  m.faces = d.faces.defined() ? d.faces : torch::empty({0, 3}, torch::kInt64);
  m.colors = d.colors;
  return m;
}

}  // namespace higs
