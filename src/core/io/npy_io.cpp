#include "core/io/npy_io.h"

#include <algorithm>
#include <cstring>
#include <regex>
#include <sstream>

#include "core/base/error.h"
#include "core/base/file_util.h"

namespace higs {
namespace {

struct DtypeCode {
  const char* descr;
  torch::ScalarType type;
};

constexpr DtypeCode kCodes[] = {{"<f4", torch::kFloat32}, {"<f8", torch::kFloat64},
                                {"<i4", torch::kInt32},   {"<i8", torch::kInt64},
                                {"|u1", torch::kUInt8},   {"|b1", torch::kBool}};

bool host_is_little_endian() {
  const uint16_t one = 1;
  uint8_t b;
  std::memcpy(&b, &one, 1);
  return b == 1;
}

}  // namespace

torch::Tensor read_npy(const std::string& path) {
  const std::string where = "npy file '" + path + "'";
  const std::string bytes = read_file(path);
  if (bytes.size() < 10 || bytes.compare(0, 6, "\x93NUMPY") != 0) {
    throw Error(where + " does not start with the .npy magic string");
  }
  const int major = static_cast<uint8_t>(bytes[6]);
  size_t header_len = 0, offset = 0;
  if (major == 1) {
    header_len = static_cast<uint8_t>(bytes[8]) | (size_t(static_cast<uint8_t>(bytes[9])) << 8);
    offset = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) throw Error(where + " is truncated");
    for (int i = 0; i < 4; ++i) header_len |= size_t(static_cast<uint8_t>(bytes[8 + i])) << (8 * i);
    offset = 12;
  } else {
    throw Error(where + " has unsupported format version " + std::to_string(major));
  }
  if (bytes.size() < offset + header_len) throw Error(where + " is truncated in its header");
  const std::string header = bytes.substr(offset, header_len);
  std::smatch m;
  if (!std::regex_search(header, m, std::regex("'descr'\\s*:\\s*'([^']*)'"))) {
    throw Error(where + " has no 'descr' in its header");
  }
  const std::string descr = m[1];
  const DtypeCode* code = nullptr;
  for (const auto& c : kCodes) {
    if (descr == c.descr) code = &c;
  }
  if (!code) throw Error(where + " has dtype '" + descr + "'; supported: <f4 <f8 <i4 <i8 |u1 |b1");
  if (std::regex_search(header, std::regex("'fortran_order'\\s*:\\s*True"))) {
    throw Error(where + " is in Fortran order; save a C-order array");
  }
  if (!std::regex_search(header, m, std::regex("'shape'\\s*:\\s*\\(([^)]*)\\)"))) {
    throw Error(where + " has no 'shape' in its header");
  }
  std::vector<int64_t> shape;
  const std::string dims = m[1];
  const std::regex number("\\d+");
  // The data size is checked against the file before anything is allocated,
  // so a lying shape cannot ask for terabytes.
  const size_t start = offset + header_len;
  const double available = double(bytes.size() - start);
  double data_bytes = double(c10::elementSize(code->type));
  for (auto it = std::sregex_iterator(dims.begin(), dims.end(), number);
       it != std::sregex_iterator(); ++it) {
    const std::string digits = it->str();
    const double d = digits.size() > 15 ? 1e18 : std::stod(digits);
    data_bytes *= d;
    shape.push_back(d > 1e15 ? int64_t(1e15) : static_cast<int64_t>(d));
  }
  if (data_bytes > available) {
    throw Error(where + " is truncated: shape needs " + std::to_string(int64_t(std::min(data_bytes, 9e18))) +
                " data bytes, the file has " + std::to_string(bytes.size() - start));
  }
  auto t = torch::empty(shape, torch::dtype(code->type));
  if (!host_is_little_endian()) throw Error(where + ": big-endian hosts are not supported");
  if (t.numel() > 0) std::memcpy(t.data_ptr(), bytes.data() + start, static_cast<size_t>(data_bytes));
  return t;
}

void write_npy(const std::string& path, const torch::Tensor& tensor) {
  const torch::Tensor t = tensor.detach().to(torch::kCPU).contiguous();
  const DtypeCode* code = nullptr;
  for (const auto& c : kCodes) {
    if (t.scalar_type() == c.type) code = &c;
  }
  if (!code) throw Error("write_npy('" + path + "'): unsupported dtype " + std::string(c10::toString(t.scalar_type())));
  if (!host_is_little_endian()) throw Error("write_npy('" + path + "'): big-endian hosts are not supported");
  std::ostringstream h;
  h << "{'descr': '" << code->descr << "', 'fortran_order': False, 'shape': (";
  for (int64_t d = 0; d < t.dim(); ++d) h << t.size(d) << (t.dim() == 1 || d + 1 < t.dim() ? "," : "");
  h << "), }";
  std::string header = h.str();
  // Pad with spaces so the data starts on a 64-byte boundary, ending in '\n'.
  const size_t total = 10 + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header.push_back('\n');
  std::string out = "\x93NUMPY";
  out.push_back('\x01');
  out.push_back('\x00');
  out.push_back(static_cast<char>(header.size() & 0xff));
  out.push_back(static_cast<char>((header.size() >> 8) & 0xff));
  out += header;
  out.append(static_cast<const char*>(t.data_ptr()), t.numel() * t.element_size());
  write_file_atomic(path, out);
}

}  // namespace higs
