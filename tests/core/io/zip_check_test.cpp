#include "core/io/zip_check.h"

#include <gtest/gtest.h>
#include <torch/serialize.h>

#include <sstream>

#include "core/base/error.h"

namespace higs {
namespace {

std::string small_archive() {
  torch::serialize::OutputArchive a;
  a.write("t", torch::arange(1000, torch::kFloat32));
  a.write("meta", c10::IValue(std::string("{\"k\": 1}")));
  std::ostringstream s;
  a.save_to(s);
  return s.str();
}

TEST(ZipCheck, AcceptsLibTorchArchives) { EXPECT_NO_THROW(verify_zip_archive(small_archive(), "f")); }

TEST(ZipCheck, EveryFlippedByteOrCutIsCaughtOrHarmless) {
  // A flip anywhere either fails the check or lands in bytes no reader uses
  // (local header copies, padding); it never crashes the walker.
  const std::string good = small_archive();
  int caught = 0;
  for (size_t i = 0; i < good.size(); i += 7) {
    std::string b = good;
    b[i] ^= 0x5a;
    try {
      verify_zip_archive(b, "f");
    } catch (const Error& e) {
      ++caught;
      EXPECT_NE(std::string(e.what()).find("f is corrupt"), std::string::npos);
    }
  }
  EXPECT_GT(caught, int(good.size() / 7) / 2);  // tensor data dominates the file
  for (size_t n : {size_t(0), size_t(10), good.size() / 2, good.size() - 1}) {
    EXPECT_THROW(verify_zip_archive(good.substr(0, n), "f"), Error) << n;
  }
}

}  // namespace
}  // namespace higs
