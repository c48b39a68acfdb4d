// higs_infer render on a small PLY: views, sizes, the effective config and
// clear errors.
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "core/io/ply_io.h"
#include "support/mesh_fixtures.h"
#include "support/test_util.h"

namespace higs {
namespace {

using test::bin;
using test::run_command;

std::string write_cube(const std::string& dir) {
  const TriangleMesh m = test::unit_cube();
  const std::string path = dir + "/cube.ply";
  write_ply(path, m);
  return path;
}

TEST(RenderCli, WritesPicturesForEachViewKind) {
  const std::string dir = test::temp_dir("render_cli");
  const std::string mesh = write_cube(dir);
  for (const std::string view : {"top", "oblique", "'pose:0.5 0.5 3 1 0 0 0'"}) {
    const std::string out = dir + "/cube.png";
    std::filesystem::remove(out);
    const auto r = run_command(bin("higs_infer") + " --quiet render --mesh " + mesh + " --out " +
                               out + " --width 64 --height 48 --view " + view);
    ASSERT_EQ(r.exit_code, 0) << view << ": " << r.output;
    const cv::Mat img = cv::imread(out, cv::IMREAD_COLOR);
    ASSERT_FALSE(img.empty()) << view;
    EXPECT_EQ(img.cols, 64);
    EXPECT_EQ(img.rows, 48);
    // Some pixels show the cube (not the white background).
    EXPECT_GT(cv::countNonZero(img.reshape(1) < 250), 30) << view;
    EXPECT_TRUE(std::filesystem::exists(out + ".config.json"));
  }
  std::filesystem::remove_all(dir);
}

TEST(RenderCli, BadViewAndMissingMeshFailWithOneLine) {
  const std::string dir = test::temp_dir("render_cli_bad");
  const std::string mesh = write_cube(dir);
  const auto bad = run_command(bin("higs_infer") + " render --mesh " + mesh + " --out " + dir +
                               "/x.png --view side");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("--view"), std::string::npos) << bad.output;
  const auto missing = run_command(bin("higs_infer") + " render --mesh " + dir +
                                   "/none.ply --out " + dir + "/x.png");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.output.find("none.ply"), std::string::npos) << missing.output;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace higs
