#include "core/base/output_paths.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/base/error.h"
#include "core/base/file_util.h"
#include "core/base/memory_budget.h"
#include "support/test_util.h"

namespace higs {
namespace {

namespace fs = std::filesystem;

void touch(const fs::path& p, const std::string& text = "x") {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

template <typename Fn>
std::string error_of(Fn fn) {
  try {
    fn();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(OutputPaths, OutputEqualToAnInputIsRefused) {
  const fs::path dir = test::temp_dir("out_eq_in");
  touch(dir / "map.higs");
  const std::string e = error_of([&] {
    require_output_not_input("--out", (dir / "sub/../map.higs").string(), {{"--map", (dir / "map.higs").string()}});
  });
  EXPECT_NE(e.find("is the input --map"), std::string::npos) << e;
  // A file that does not exist yet is compared by its normalised path.
  EXPECT_FALSE(error_of([&] {
                 require_output_not_input("--out", (dir / "./q.csv").string(), {{"--points", (dir / "q.csv").string()}});
               }).empty());
  EXPECT_TRUE(error_of([&] {
                require_output_not_input("--out", (dir / "mesh.ply").string(), {{"--map", (dir / "map.higs").string()}, {"--decoder", ""}});
              }).empty());
}

TEST(OutputPaths, UnwritableOutputFailsBeforeAnyWork) {
  if (::geteuid() == 0) GTEST_SKIP() << "root writes into read-only folders";
  const fs::path dir = test::temp_dir("out_ro");
  fs::create_directories(dir / "ro");
  fs::permissions(dir / "ro", fs::perms::owner_read | fs::perms::owner_exec);
  const std::string e = error_of([&] { require_writable_file("--out", (dir / "ro/x.ply").string()); });
  EXPECT_NE(e.find("not writable"), std::string::npos) << e;
  const std::string f = error_of([&] { StagedFolder s("--out", (dir / "ro/run").string()); });
  EXPECT_NE(f.find("not writable"), std::string::npos) << f;
  fs::permissions(dir / "ro", fs::perms::owner_all);
  EXPECT_NE(error_of([&] { require_writable_file("--out", dir.string()); }).find("is a folder"), std::string::npos);
}

TEST(OutputPaths, StagedFolderAppearsWholeAndReplacesAnOldOutput) {
  const fs::path dir = test::temp_dir("staged");
  const fs::path out = dir / "run";
  {
    StagedFolder s("--out", out.string());
    touch(s.staged("map.higs"), "new-map");
    EXPECT_FALSE(fs::exists(out));  // nothing visible before commit
    s.commit();
  }
  EXPECT_TRUE(fs::exists(out / "map.higs"));
  EXPECT_TRUE(fs::exists(out / kOutputMarker));
  {
    StagedFolder s("--out", out.string());
    touch(s.staged("mesh.ply"), "second");
    s.commit();
  }
  // The second run's folder replaced the first one as a whole: no mix.
  EXPECT_FALSE(fs::exists(out / "map.higs"));
  EXPECT_TRUE(fs::exists(out / "mesh.ply"));
  {
    StagedFolder s("--out", out.string());
    touch(s.staged("map.higs"), "abandoned");
  }  // not committed (an error mid-way): the old folder stays, the staging goes
  EXPECT_TRUE(fs::exists(out / "mesh.ply"));
  EXPECT_FALSE(fs::exists(out / "map.higs"));
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().filename(), "run") << e.path();
}

TEST(OutputPaths, StagedFolderRefusesAUsersFolderAndInputsInside) {
  const fs::path dir = test::temp_dir("staged_refuse");
  touch(dir / "home/notes.txt");
  const std::string e = error_of([&] { StagedFolder s("--out", (dir / "home").string()); });
  EXPECT_NE(e.find("no higs command wrote"), std::string::npos) << e;
  EXPECT_TRUE(fs::exists(dir / "home/notes.txt"));
  touch(dir / "old/config.json");
  touch(dir / "old/map.higs");
  const std::string f = error_of([&] {
    StagedFolder s("--out", (dir / "old").string(), {{"--map", (dir / "old/map.higs").string()}});
  });
  EXPECT_NE(f.find("lies inside --out"), std::string::npos) << f;
  touch(dir / "file");
  EXPECT_NE(error_of([&] { StagedFolder s("--out", (dir / "file").string()); }).find("not a folder"),
            std::string::npos);
}

TEST(OutputPaths, StaleTemporariesOfDeadProcessesAreRemoved) {
  const fs::path dir = test::temp_dir("stale_tmp");
  // A pid that is surely gone: a child that has exited and been reaped.
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ::waitpid(child, nullptr, 0);
  const std::string dead = std::to_string(child), alive = std::to_string(::getpid());
  touch(dir / ("mesh.ply.tmp-" + dead + "-123"));
  touch(dir / ("mesh.ply.tmp-" + alive + "-456"));
  touch(dir / ("." + std::string("run") + ".partial-" + dead + "/map.higs"));
  touch(dir / "mesh.ply.tmpfoo");  // not ours
  require_writable_file("--out", (dir / "mesh.ply").string());
  EXPECT_FALSE(fs::exists(dir / ("mesh.ply.tmp-" + dead + "-123")));
  EXPECT_TRUE(fs::exists(dir / ("mesh.ply.tmp-" + alive + "-456")));
  EXPECT_TRUE(fs::exists(dir / "mesh.ply.tmpfoo"));
  StagedFolder s("--out", (dir / "run").string());
  EXPECT_FALSE(fs::exists(dir / (".run.partial-" + dead)));
}

TEST(MemoryBudget, RefusesAnEstimateOverTheBudgetNamingTheKey) {
  EXPECT_GT(physical_memory_bytes(), 0);
  set_memory_budget_bytes(int64_t(1) << 30);
  EXPECT_EQ(memory_budget_bytes(), int64_t(1) << 30);
  EXPECT_NO_THROW(require_memory(1e8, "small"));
  const std::string e = error_of([] { require_memory(3.5 * (1 << 30), "map.mapping.sampling.rays_per_frame = 9", "why"); });
  EXPECT_NE(e.find("map.mapping.sampling.rays_per_frame = 9 needs about 3.50 GiB (why)"), std::string::npos) << e;
  EXPECT_NE(e.find("1.00 GiB"), std::string::npos) << e;
  EXPECT_FALSE(error_of([] { require_memory(std::nan(""), "nan"); }).empty());
  set_memory_budget_bytes(0);  // back to the default: a fraction of RAM
  EXPECT_LT(memory_budget_bytes(), physical_memory_bytes() + 1);
}

}  // namespace
}  // namespace higs
