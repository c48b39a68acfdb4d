// PLY reader (see ply_io.h for what is understood).
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "core/base/error.h"
#include "core/base/file_util.h"
#include "core/io/ply_io.h"

namespace higs {
namespace {

constexpr bool kHostLittleEndian = __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;

enum class Type { kI8, kU8, kI16, kU16, kI32, kU32, kF32, kF64 };

struct Property {
  std::string name;
  Type type = Type::kF32;  // value type (list items for lists)
  bool is_list = false;
  Type count_type = Type::kU8;
};

struct Element {
  std::string name;
  int64_t count = 0;
  std::vector<Property> props;
};

struct Header {
  PlyFormat format = PlyFormat::kAscii;
  std::vector<Element> elements;
  size_t body_offset = 0;
};

int type_size(Type t) {
  switch (t) {
    case Type::kI8: case Type::kU8: return 1;
    case Type::kI16: case Type::kU16: return 2;
    case Type::kI32: case Type::kU32: case Type::kF32: return 4;
    case Type::kF64: return 8;
  }
  return 4;
}

bool parse_type(const std::string& s, Type& t) {
  static const std::pair<const char*, Type> kNames[] = {
      {"char", Type::kI8},    {"int8", Type::kI8},     {"uchar", Type::kU8},
      {"uint8", Type::kU8},   {"short", Type::kI16},   {"int16", Type::kI16},
      {"ushort", Type::kU16}, {"uint16", Type::kU16},  {"int", Type::kI32},
      {"int32", Type::kI32},  {"uint", Type::kU32},    {"uint32", Type::kU32},
      {"float", Type::kF32},  {"float32", Type::kF32}, {"double", Type::kF64},
      {"float64", Type::kF64}};
  for (const auto& [name, type] : kNames) {
    if (s == name) {
      t = type;
      return true;
    }
  }
  return false;
}

Header parse_header(const std::string& data, const std::string& path) {
  auto fail = [&](const std::string& m) -> Error { return Error("PLY file '" + path + "': " + m); };
  if (data.compare(0, 3, "ply") != 0) throw fail("does not start with 'ply'");
  Header h;
  size_t pos = 0;
  bool have_format = false;
  int line_no = 0;
  while (true) {
    const size_t eol = data.find('\n', pos);
    if (eol == std::string::npos) throw fail("header has no 'end_header' line");
    std::string line = data.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream in(line);
    std::string key;
    in >> key;
    if (key == "end_header") break;
    if (key.empty() || key == "ply" || key == "comment" || key == "obj_info") continue;
    auto bad = [&]() {
      return fail("bad header line " + std::to_string(line_no) + ": '" + line + "'");
    };
    if (key == "format") {
      std::string f, version;
      in >> f >> version;
      if (f == "ascii") h.format = PlyFormat::kAscii;
      else if (f == "binary_little_endian") h.format = PlyFormat::kBinaryLittleEndian;
      else if (f == "binary_big_endian") h.format = PlyFormat::kBinaryBigEndian;
      else throw fail("unknown format '" + f + "'");
      have_format = true;
    } else if (key == "element") {
      Element e;
      if (!(in >> e.name >> e.count) || e.count < 0) throw bad();
      h.elements.push_back(e);
    } else if (key == "property") {
      if (h.elements.empty()) throw bad();
      Property p;
      std::string t;
      in >> t;
      if (t == "list") {
        std::string ct, vt;
        in >> ct >> vt >> p.name;
        p.is_list = true;
        if (!parse_type(ct, p.count_type) || !parse_type(vt, p.type) || p.name.empty()) throw bad();
        if (p.count_type == Type::kF32 || p.count_type == Type::kF64) throw bad();
      } else {
        in >> p.name;
        if (!parse_type(t, p.type) || p.name.empty()) throw bad();
      }
      h.elements.back().props.push_back(p);
    } else {
      throw bad();
    }
  }
  if (!have_format) throw fail("header has no 'format' line");
  h.body_offset = pos;
  // A lying element count must not make the reader allocate for it: every
  // element takes at least this many bytes of the body (binary: its scalar
  // properties and list counts; ASCII: one character and a separator per
  // property), so larger counts cannot fit in the file.
  double needed = 0;
  for (const Element& e : h.elements) {
    double per = 0;
    for (const Property& p : e.props) {
      per += h.format == PlyFormat::kAscii ? 2.0 : double(type_size(p.is_list ? p.count_type : p.type));
    }
    needed += double(e.count) * std::max(per, 1.0);
  }
  const double body = double(data.size() - pos);
  if (needed > body + 1) {
    throw fail("header promises elements needing at least " + std::to_string(int64_t(needed)) +
               " bytes, but the body has " + std::to_string(int64_t(body)) + " (truncated or lying header)");
  }
  return h;
}

// Reads scalar values of the body one at a time, as double.
class BodyReader {
 public:
  BodyReader(const std::string& data, size_t offset, PlyFormat format, const std::string& path)
      : p_(data.data() + offset), end_(data.data() + data.size()), format_(format), path_(path) {}

  double value(Type t) { return format_ == PlyFormat::kAscii ? ascii() : binary(t); }

  // A list count or vertex index: the value must be a whole number that an
  // int64 holds exactly (an ASCII "2e20", or a float-typed index, is an error).
  int64_t integer(Type t) {
    const double v = value(t);
    if (!(std::abs(v) <= 9007199254740992.0) || v != std::floor(v)) {  // 2^53; also NaN
      throw Error("PLY file '" + path_ + "': " + std::to_string(v) + " is not a valid count or index");
    }
    return static_cast<int64_t>(v);
  }

  void skip(Type t, int64_t n) {
    if (n < 0) throw Error("PLY file '" + path_ + "': negative list length");
    if (format_ != PlyFormat::kAscii) {
      const int64_t bytes = n * type_size(t);
      if (end_ - p_ < bytes) throw truncated();
      p_ += bytes;
    } else {
      for (int64_t i = 0; i < n; ++i) ascii();
    }
  }

  Error truncated() const { return Error("PLY file '" + path_ + "': body is truncated"); }

 private:
  double ascii() {
    while (p_ < end_ && (*p_ == ' ' || *p_ == '\n' || *p_ == '\r' || *p_ == '\t')) ++p_;
    if (p_ >= end_) throw truncated();
    double v = 0;
    const char* start = p_ + (*p_ == '+' ? 1 : 0);
    auto r = std::from_chars(start, end_, v);
    if (r.ec != std::errc()) {
      throw Error("PLY file '" + path_ + "': bad number '" +
                  std::string(p_, std::min<size_t>(16, end_ - p_)) + "'");
    }
    p_ = r.ptr;
    return v;
  }

  template <class T>
  double read_as() {
    T v;
    std::memcpy(&v, p_, sizeof(T));
    if ((format_ == PlyFormat::kBinaryLittleEndian) != kHostLittleEndian) {
      char b[sizeof(T)];
      std::memcpy(b, &v, sizeof(T));
      for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
      std::memcpy(&v, b, sizeof(T));
    }
    p_ += sizeof(T);
    return static_cast<double>(v);
  }

  double binary(Type t) {
    if (end_ - p_ < type_size(t)) throw truncated();
    switch (t) {
      case Type::kI8: return read_as<int8_t>();
      case Type::kU8: return read_as<uint8_t>();
      case Type::kI16: return read_as<int16_t>();
      case Type::kU16: return read_as<uint16_t>();
      case Type::kI32: return read_as<int32_t>();
      case Type::kU32: return read_as<uint32_t>();
      case Type::kF32: return read_as<float>();
      case Type::kF64: return read_as<double>();
    }
    return 0;
  }

  const char* p_;
  const char* end_;
  PlyFormat format_;
  const std::string& path_;
};

int slot_of(const std::string& name, const char* const* names) {
  for (int k = 0; k < 3; ++k) {
    if (name == names[k]) return k;
  }
  return -1;
}

}  // namespace

TriangleMesh read_ply(const std::string& path) {
  const std::string data = read_file(path);
  const Header h = parse_header(data, path);
  BodyReader in(data, h.body_offset, h.format, path);
  auto fail = [&](const std::string& m) { return Error("PLY file '" + path + "': " + m); };

  std::vector<float> xyz, nrm, rgb_values;
  std::vector<int64_t> faces;
  int64_t nv = 0, max_index = -1;
  bool seen_vertex = false, has_normals = false, has_colors = false, seen_face = false;
  static const char* const kXyz[] = {"x", "y", "z"};
  static const char* const kNormal[] = {"nx", "ny", "nz"};
  static const char* const kRgb[] = {"red", "green", "blue"};
  static const char* const kRgbShort[] = {"r", "g", "b"};
  static const char* const kRgbDiffuse[] = {"diffuse_red", "diffuse_green", "diffuse_blue"};

  for (const Element& e : h.elements) {
    if (e.name == "vertex" && !seen_vertex) {
      seen_vertex = true;
      nv = e.count;
      // Per property: 0 = position, 1 = normal, 2 = colour, -1 = skipped; plus axis.
      std::vector<std::pair<int, int>> role;
      int found[3] = {0, 0, 0};
      std::vector<bool> colour_is_float;
      for (const Property& p : e.props) {
        int target = -1, k = -1;
        if (!p.is_list) {
          if ((k = slot_of(p.name, kXyz)) >= 0) target = 0;
          else if ((k = slot_of(p.name, kNormal)) >= 0) target = 1;
          else if ((k = slot_of(p.name, kRgb)) >= 0 || (k = slot_of(p.name, kRgbShort)) >= 0 ||
                   (k = slot_of(p.name, kRgbDiffuse)) >= 0) target = 2;
        }
        if (target >= 0) found[target] |= 1 << k;
        role.emplace_back(target, k);
        colour_is_float.push_back(p.type == Type::kF32 || p.type == Type::kF64);
      }
      if (found[0] != 7) throw fail("vertex element lacks x, y or z");
      has_normals = found[1] == 7;
      has_colors = found[2] == 7;
      xyz.resize(3 * nv);
      if (has_normals) nrm.resize(3 * nv);
      if (has_colors) rgb_values.resize(3 * nv);
      for (int64_t i = 0; i < nv; ++i) {
        for (size_t j = 0; j < e.props.size(); ++j) {
          const Property& p = e.props[j];
          if (p.is_list) {
            in.skip(p.type, in.integer(p.count_type));
            continue;
          }
          const double v = in.value(p.type);
          const auto [target, k] = role[j];
          if (target == 0) xyz[3 * i + k] = static_cast<float>(v);
          if (target == 1 && has_normals) nrm[3 * i + k] = static_cast<float>(v);
          // Float colours are in [0,1] by convention; integer ones in [0,255].
          if (target == 2 && has_colors) {
            rgb_values[3 * i + k] = static_cast<float>(colour_is_float[j] ? v * 255.0 : v);
          }
        }
      }
    } else if (e.name == "face" && !seen_face) {
      seen_face = true;
      faces.reserve(3 * e.count);
      for (int64_t i = 0; i < e.count; ++i) {
        for (const Property& p : e.props) {
          const bool indices =
              p.is_list && (p.name == "vertex_indices" || p.name == "vertex_index");
          if (!p.is_list) {
            in.skip(p.type, 1);
            continue;
          }
          const auto n = in.integer(p.count_type);
          if (!indices) {
            in.skip(p.type, n);
            continue;
          }
          if (n < 3) {
            throw fail("face " + std::to_string(i) + " has " + std::to_string(n) + " vertices");
          }
          int64_t first = 0, prev = 0;
          for (int64_t k = 0; k < n; ++k) {
            const auto idx = in.integer(p.type);
            if (idx < 0) {
              throw fail("face " + std::to_string(i) + " uses vertex " + std::to_string(idx));
            }
            max_index = std::max(max_index, idx);
            if (k == 0) first = idx;
            if (k >= 2) faces.insert(faces.end(), {first, prev, idx});  // fan
            prev = idx;
          }
        }
      }
    } else {
      for (int64_t i = 0; i < e.count; ++i) {
        for (const Property& p : e.props) {
          in.skip(p.type, p.is_list ? in.integer(p.count_type) : 1);
        }
      }
    }
  }
  if (!seen_vertex) throw fail("no vertex element");
  // Checked after the body: the face element may come before the vertices.
  if (max_index >= nv) {
    throw fail("a face uses vertex " + std::to_string(max_index) + " of " + std::to_string(nv));
  }

  TriangleMesh mesh;
  mesh.vertices = torch::from_blob(xyz.data(), {nv, 3}, torch::kFloat32).clone();
  const auto nf = static_cast<int64_t>(faces.size() / 3);
  mesh.faces = torch::from_blob(faces.data(), {nf, 3}, torch::kInt64).clone();
  if (has_normals) mesh.normals = torch::from_blob(nrm.data(), {nv, 3}, torch::kFloat32).clone();
  if (has_colors) {
    mesh.colors = torch::from_blob(rgb_values.data(), {nv, 3}, torch::kFloat32)
                      .round()
                      .clamp(0, 255)
                      .to(torch::kUInt8);
  }
  return mesh;
}

}  // namespace higs
