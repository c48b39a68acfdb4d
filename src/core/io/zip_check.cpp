#include "core/io/zip_check.h"

#include <zlib.h>

#include <cstdint>
#include <algorithm>
#include <cstring>

#include "core/base/error.h"

namespace higs {
namespace {

// Zip layout: PKWARE APPNOTE.TXT 6.3 (sections 4.3.7 local header, 4.3.12
// central directory header, 4.3.14-4.3.16 end records, 4.5.3 zip64 extra).
constexpr uint32_t kLocalSig = 0x04034b50, kCentralSig = 0x02014b50, kEndSig = 0x06054b50;
constexpr uint32_t kZip64EndSig = 0x06064b50, kZip64LocatorSig = 0x07064b50;

class Reader {
 public:
  Reader(const std::string& bytes, const std::string& where) : b_(bytes), where_(where) {}
  uint64_t u(uint64_t at, int n) const {
    if (at > b_.size() || uint64_t(n) > b_.size() - at) fail("a record reaches past the end of the file");
    uint64_t v = 0;
    for (int i = n - 1; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(b_[at + i]);
    return v;
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw Error(where_ + " is corrupt or truncated: " + what);
  }
  size_t size() const { return b_.size(); }
  const char* data() const { return b_.data(); }

 private:
  const std::string& b_;
  const std::string& where_;
};

// CRC-32 of the raw-deflate stream at `data` (`size` bytes) inflated, or
// false when it does not inflate to exactly `expected_size` bytes.
bool inflated_crc(const char* data, uint64_t size, uint64_t expected_size, uLong& crc) {
  z_stream zs{};
  if (inflateInit2(&zs, -MAX_WBITS) != Z_OK) return false;
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data));
  zs.avail_in = static_cast<uInt>(std::min<uint64_t>(size, 1u << 30));
  unsigned char out[1 << 15];
  uint64_t produced = 0;
  crc = crc32(0L, Z_NULL, 0);
  int rc = Z_OK;
  while (rc == Z_OK) {
    zs.next_out = out;
    zs.avail_out = sizeof(out);
    rc = inflate(&zs, Z_NO_FLUSH);
    const uint64_t n = sizeof(out) - zs.avail_out;
    produced += n;
    if (produced > expected_size) break;  // more than the directory says
    crc = crc32(crc, out, static_cast<uInt>(n));
    if (rc == Z_BUF_ERROR && zs.avail_in == 0) break;
  }
  inflateEnd(&zs);
  return rc == Z_STREAM_END && produced == expected_size;
}

struct Directory {
  uint64_t entries = 0, offset = 0, size = 0;
};

Directory find_directory(const Reader& r) {
  if (r.size() < 22) r.fail("no end-of-archive record");
  const uint64_t lowest = r.size() > 22 + 65535 ? r.size() - 22 - 65535 : 0;
  for (uint64_t at = r.size() - 22;; --at) {
    if (r.u(at, 4) == kEndSig) {
      Directory d{r.u(at + 10, 2), r.u(at + 16, 4), r.u(at + 12, 4)};
      if ((d.entries == 0xFFFF || d.offset == 0xFFFFFFFF || d.size == 0xFFFFFFFF) && at >= 20 &&
          r.u(at - 20, 4) == kZip64LocatorSig) {
        const uint64_t z = r.u(at - 20 + 8, 8);
        if (r.u(z, 4) != kZip64EndSig) r.fail("bad zip64 end record");
        d = {r.u(z + 32, 8), r.u(z + 48, 8), r.u(z + 40, 8)};
      }
      return d;
    }
    if (at == lowest) break;
  }
  r.fail("no end-of-archive record");
}

}  // namespace

void verify_zip_archive(const std::string& bytes, const std::string& where) {
  const Reader r(bytes, where);
  const Directory dir = find_directory(r);
  if (dir.offset > r.size() || dir.size > r.size() - dir.offset) r.fail("the directory lies outside the file");
  uint64_t at = dir.offset;
  for (uint64_t e = 0; e < dir.entries; ++e) {
    if (r.u(at, 4) != kCentralSig) r.fail("directory entry " + std::to_string(e) + " is damaged");
    const uint64_t method = r.u(at + 10, 2);
    const uint64_t crc = r.u(at + 16, 4);
    uint64_t csize = r.u(at + 20, 4), usize = r.u(at + 24, 4), local = r.u(at + 42, 4);
    const uint64_t name_len = r.u(at + 28, 2), extra_len = r.u(at + 30, 2), comment_len = r.u(at + 32, 2);
    if (name_len > 0) r.u(at + 46 + name_len - 1, 1);  // the name lies inside the file
    const std::string name(bytes.data() + at + 46, name_len);
    // zip64 extra field: 8-byte values for the fields saturated above, in order.
    for (uint64_t x = at + 46 + name_len; x + 4 <= at + 46 + name_len + extra_len;) {
      const uint64_t id = r.u(x, 2), len = r.u(x + 2, 2);
      if (id == 0x0001) {
        uint64_t p = x + 4;
        if (usize == 0xFFFFFFFF) usize = r.u(p, 8), p += 8;
        if (csize == 0xFFFFFFFF) csize = r.u(p, 8), p += 8;
        if (local == 0xFFFFFFFF) local = r.u(p, 8);
      }
      x += 4 + len;
    }
    if (r.u(local, 4) != kLocalSig) r.fail("record '" + name + "' has no header at its offset");
    const uint64_t data = local + 30 + r.u(local + 26, 2) + r.u(local + 28, 2);
    if (data > r.size() || csize > r.size() - data) r.fail("record '" + name + "' reaches past the end of the file");
    if (method == 0) {
      if (csize != usize) r.fail("record '" + name + "' has inconsistent sizes");
      uLong c = crc32(0L, Z_NULL, 0);
      for (uint64_t done = 0; done < csize;) {  // crc32 takes 32-bit lengths
        const uint64_t n = std::min<uint64_t>(csize - done, 1u << 30);
        c = crc32(c, reinterpret_cast<const Bytef*>(r.data() + data + done), static_cast<uInt>(n));
        done += n;
      }
      if (c != crc) r.fail("record '" + name + "' fails its CRC-32 check");
    } else if (method == 8) {  // deflate (LibTorch compresses its code records)
      uLong c = 0;
      if (!inflated_crc(r.data() + data, csize, usize, c)) r.fail("record '" + name + "' does not inflate");
      if (c != crc) r.fail("record '" + name + "' fails its CRC-32 check");
    } else {
      r.fail("record '" + name + "' uses compression method " + std::to_string(method));
    }
    at += 46 + name_len + extra_len + comment_len;
  }
}

}  // namespace higs
