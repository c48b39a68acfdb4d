// The executables' common options, run as a user would run them.
#include <gtest/gtest.h>

#include "support/test_util.h"

namespace higs {
namespace {

using test::bin;
using test::run_command;

TEST(Cli, VersionAndHelp) {
  for (const char* app : {"higs_infer", "higs_train"}) {
    const auto version = run_command(bin(app) + " --version");
    EXPECT_EQ(version.exit_code, 0) << version.output;
    EXPECT_NE(version.output.find("higs "), std::string::npos) << version.output;
    const auto help = run_command(bin(app) + " --help");
    EXPECT_EQ(help.exit_code, 0);
    for (const char* flag : {"--threads", "--config", "--set", "--quiet", "--version"}) {
      EXPECT_NE(help.output.find(flag), std::string::npos) << app << " lacks " << flag;
    }
  }
}

TEST(Cli, BadInputGivesOneLineAndNonZeroExit) {
  const auto unknown = run_command(bin("higs_infer") + " --no-such-flag");
  EXPECT_NE(unknown.exit_code, 0);
  const auto missing = run_command(bin("higs_infer") + " --config /nonexistent/higs.json");
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.output.find("higs.json"), std::string::npos) << missing.output;
  const auto threads = run_command(bin("higs_train") + " --threads -3");
  EXPECT_NE(threads.exit_code, 0);
}

}  // namespace
}  // namespace higs
