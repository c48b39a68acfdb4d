#include "core/io/npy_io.h"

#include <gtest/gtest.h>

#include "core/base/error.h"
#include "core/base/file_util.h"
#include "core/io/point_table_io.h"
#include "support/test_util.h"

namespace higs {
namespace {

TEST(NpyIo, RoundTripKeepsShapeDtypeAndValues) {
  const std::string dir = test::temp_dir("npy_roundtrip");
  torch::manual_seed(0);
  const std::vector<torch::Tensor> cases = {
      torch::randn({7, 3}), torch::randn({2, 3, 4}, torch::kFloat64),
      torch::randint(-5, 5, {11}, torch::kInt32), torch::randint(0, 1000, {3, 2}, torch::kInt64),
      torch::randint(0, 255, {4, 4}, torch::kUInt8), torch::rand({5}) > 0.5, torch::zeros({0, 3})};
  for (size_t i = 0; i < cases.size(); ++i) {
    const std::string path = dir + "/a" + std::to_string(i) + ".npy";
    write_npy(path, cases[i]);
    const auto back = read_npy(path);
    EXPECT_EQ(back.scalar_type(), cases[i].scalar_type()) << i;
    EXPECT_EQ(back.sizes(), cases[i].sizes()) << i;
    EXPECT_TRUE(torch::equal(back, cases[i])) << i;
    // The data starts on a 64-byte boundary, as numpy writes it.
    const std::string bytes = read_file(path);
    EXPECT_EQ((bytes.size() - cases[i].numel() * cases[i].element_size()) % 64, 0u) << i;
  }
}

TEST(NpyIo, NumpyReadsOursAndWeReadNumpys) {
  if (test::run_command("/usr/bin/python3 -c 'import numpy'").exit_code != 0) {
    GTEST_SKIP() << "/usr/bin/python3 with numpy not available";
  }
  const std::string dir = test::temp_dir("npy_numpy");
  write_npy(dir + "/ours.npy", torch::arange(12, torch::kFloat32).reshape({4, 3}));
  const auto r = test::run_command(
      "/usr/bin/python3 -c \"import numpy as np; a = np.load('" + dir +
      "/ours.npy'); assert a.shape == (4, 3) and a.dtype == np.float32 and a[3, 2] == 11; "
      "np.save('" + dir + "/theirs.npy', np.arange(6, dtype=np.float64).reshape(2, 3) * 0.5)\"");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto t = read_npy(dir + "/theirs.npy");
  EXPECT_EQ(t.scalar_type(), torch::kFloat64);
  EXPECT_TRUE(torch::equal(t, torch::arange(6, torch::kFloat64).reshape({2, 3}) * 0.5));
}

TEST(NpyIo, BadFilesNameThemselves) {
  const std::string dir = test::temp_dir("npy_bad");
  write_file_atomic(dir + "/x.npy", "not an npy file at all");
  try {
    read_npy(dir + "/x.npy");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("x.npy"), std::string::npos);
  }
  write_npy(dir + "/short.npy", torch::zeros({100, 3}));
  std::string bytes = read_file(dir + "/short.npy");
  write_file_atomic(dir + "/short.npy", bytes.substr(0, bytes.size() - 8));
  EXPECT_THROW(read_npy(dir + "/short.npy"), Error);
}

TEST(PointTableIo, TextPointsWithHeaderCommentsAndCommas) {
  const std::string dir = test::temp_dir("points_text");
  write_file_atomic(dir + "/p.csv", "x,y,z\n# a comment\n1,2,3\n\n4.5, -5e-1 ,6\n");
  const auto p = read_points_file(dir + "/p.csv");
  EXPECT_TRUE(torch::equal(p, torch::tensor({{1.f, 2.f, 3.f}, {4.5f, -0.5f, 6.f}})));
  write_file_atomic(dir + "/bad.txt", "1 2 3\n1 2\n");
  try {
    read_points_file(dir + "/bad.txt");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.txt' line 2"), std::string::npos) << e.what();
  }
  write_npy(dir + "/wrong.npy", torch::zeros({4, 2}));
  EXPECT_THROW(read_points_file(dir + "/wrong.npy"), Error);
}

TEST(PointTableIo, TablesByExtension) {
  const std::string dir = test::temp_dir("points_table");
  const auto rows = torch::tensor({{1.f, 2.f}, {0.125f, -3.f}});
  write_table_file(dir + "/t.csv", rows, {"a", "b"});
  EXPECT_EQ(read_file(dir + "/t.csv"), "a,b\n1,2\n0.125,-3\n");
  write_table_file(dir + "/t.txt", rows, {"a", "b"});
  EXPECT_EQ(read_file(dir + "/t.txt"), "# a b\n1 2\n0.125 -3\n");
  write_table_file(dir + "/t.npy", rows, {"a", "b"});
  EXPECT_TRUE(torch::equal(read_npy(dir + "/t.npy"), rows));
  EXPECT_THROW(write_table_file(dir + "/t.csv", rows, {"a"}), Error);
}

}  // namespace
}  // namespace higs
