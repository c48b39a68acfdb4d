#include "core/io/point_table_io.h"

#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "core/base/error.h"
#include "core/base/file_util.h"
#include "core/io/npy_io.h"
#include "core/io/ply_io.h"

namespace higs {
namespace {

std::string extension(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  for (auto& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

// Parses up to 3 leading numbers of `line` (separators: space, tab, comma).
int parse_xyz(const std::string& line, float* xyz) {
  const char* s = line.c_str();
  int count = 0;
  while (count < 3) {
    while (*s == ' ' || *s == '\t' || *s == ',' || *s == '\r') ++s;
    if (!*s) break;
    char* end = nullptr;
    const float v = std::strtof(s, &end);
    if (end == s) return -1;  // not a number
    xyz[count++] = v;
    s = end;
    if (*s && *s != ' ' && *s != '\t' && *s != ',' && *s != '\r') return -1;
  }
  return count;
}

bool starts_with_number(const std::string& line) {
  const char* s = line.c_str();
  while (*s == ' ' || *s == '\t' || *s == ',' || *s == '\r') ++s;
  char* end = nullptr;
  std::strtof(s, &end);
  return end != s;
}

torch::Tensor read_text_points(const std::string& path) {
  std::istringstream in(read_file(path));
  std::vector<float> values;
  std::string line;
  int64_t line_no = 0;
  bool seen_data = false;
  while (std::getline(in, line)) {
    ++line_no;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    float xyz[3];
    const int n = parse_xyz(line, xyz);
    // A header row such as "x,y,z": only before any data, and only when its
    // first field is not a number (so "5 8 1abc" is a bad data row).
    if (n < 0 && !seen_data && !starts_with_number(line)) {
      seen_data = true;
      continue;
    }
    if (n != 3) {
      for (auto& ch : line) ch = std::isprint(static_cast<unsigned char>(ch)) ? ch : '?';
      throw Error("points file '" + path + "' line " + std::to_string(line_no) +
                  ": expected three numbers x y z, got '" + line.substr(0, 60) +
                  (line.size() > 60 ? "...'" : "'"));
    }
    seen_data = true;
    values.insert(values.end(), xyz, xyz + 3);
  }
  if (values.empty()) {
    throw Error("points file '" + path + "' holds no points (text: one 'x y z' per line)");
  }
  return torch::tensor(values, torch::kFloat32).reshape({-1, 3});
}

}  // namespace

torch::Tensor read_points_file(const std::string& path) {
  const std::string ext = extension(path);
  if (ext == ".ply") return read_ply(path).vertices.to(torch::kFloat32).contiguous();
  if (ext == ".npy") {
    const torch::Tensor t = read_npy(path);
    if (t.dim() != 2 || t.size(1) != 3 || !t.is_floating_point()) {
      throw Error("points file '" + path + "' must hold a float array [N,3], got shape " +
                  c10::str(t.sizes()) + " of " + c10::toString(t.scalar_type()));
    }
    return t.to(torch::kFloat32).contiguous();
  }
  return read_text_points(path);
}

void write_table_file(const std::string& path, const torch::Tensor& rows,
                      const std::vector<std::string>& columns) {
  if (rows.dim() != 2 || rows.size(1) != static_cast<int64_t>(columns.size())) {
    throw Error("write_table_file('" + path + "'): rows must be [N," +
                std::to_string(columns.size()) + "], got " + c10::str(rows.sizes()));
  }
  const torch::Tensor t = rows.detach().to(torch::kCPU, torch::kFloat32).contiguous();
  const std::string ext = extension(path);
  if (ext == ".npy") {
    write_npy(path, t);
    return;
  }
  const bool csv = ext == ".csv";
  const char sep = csv ? ',' : ' ';
  std::string out = csv ? "" : "# ";
  for (size_t c = 0; c < columns.size(); ++c) out += (c ? std::string(1, sep) : "") + columns[c];
  out += '\n';
  const float* v = t.data_ptr<float>();
  const int64_t n = t.size(0), k = t.size(1);
  char buf[32];
  out.reserve(out.size() + size_t(n * k * 14));
  for (int64_t i = 0; i < n; ++i) {
    for (int64_t j = 0; j < k; ++j) {
      const int len = std::snprintf(buf, sizeof(buf), "%.9g", double(v[i * k + j]));
      if (j) out += sep;
      out.append(buf, size_t(len));
    }
    out += '\n';
  }
  write_file_atomic(path, out);
}

}  // namespace higs
