// The CLI: usage errors exit 2 with a message naming the option; `lscal simulate` writes its files.
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "cli/cli_support.h"
#include "support/test_support.h"

namespace lscal {
namespace {

using testing::run_lscal;

TEST(BadCli, UsageErrorsExitTwo) {
  auto [c1, o1] = run_lscal("simulate --runs zero");
  EXPECT_EQ(c1, 2);
  EXPECT_NE(o1.find("--runs: expected an integer"), std::string::npos) << o1;
  auto [c2, o2] = run_lscal("simulate --experiment fig42 --runs 1");
  EXPECT_EQ(c2, 2);
  EXPECT_NE(o2.find("unknown experiment 'fig42'"), std::string::npos) << o2;
  auto [c3, o3] = run_lscal("simulate --frobnicate");
  EXPECT_EQ(c3, 2);
  EXPECT_NE(o3.find("unknown option --frobnicate"), std::string::npos) << o3;
  auto [c4, o4] = run_lscal("no-such-command");
  EXPECT_EQ(c4, 2);
  EXPECT_NE(o4.find("unknown command"), std::string::npos);
}

TEST(Cli, VersionIsACommand) {
  for (const char* how : {"--version", "version"}) {
    auto [code, out] = run_lscal(how);
    EXPECT_EQ(code, 0) << out;
    EXPECT_EQ(out.rfind("lscal ", 0), 0u) << out;
    EXPECT_NE(out.find('.'), std::string::npos) << out;  // "lscal 0.1.0"
  }
}

TEST(Cli, SimulateWritesCsvAndSvg) {
  const std::string dir = ::testing::TempDir() + "/lscal_simulate_test";
  auto [code, out] = run_lscal("simulate --experiment poses --runs 1 --quiet --out " + dir);
  ASSERT_EQ(code, 0) << out;
  std::ifstream csv(dir + "/poses.csv");
  std::string header, line;
  ASSERT_TRUE(std::getline(csv, header));
  EXPECT_EQ(header.rfind("experiment,x,estimator", 0), 0u);
  int rows = 0;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 9 * 5);  // N = 2..10, five estimators
  std::ifstream svg(dir + "/poses.svg");
  std::string first;
  ASSERT_TRUE(std::getline(svg, first));
  EXPECT_EQ(first.rfind("<svg", 0), 0u);
}

TEST(Cli, SimulateMotionWritesCsvAndSvg) {
  const std::string dir = ::testing::TempDir() + "/lscal_simulate_motion_test";
  auto [code, out] = run_lscal("simulate --experiment motion --runs 2 --quiet --out " + dir);
  ASSERT_EQ(code, 0) << out;
  std::ifstream csv(dir + "/motion.csv");
  std::string header, line;
  ASSERT_TRUE(std::getline(csv, header));
  EXPECT_EQ(header.rfind("scan_sigma_px,estimator,runs,failures", 0), 0u);
  int rows = 0;
  while (std::getline(csv, line)) {
    ++rows;
    EXPECT_NE(line.find(",2,0,"), std::string::npos) << line;  // 2 runs, no failure
  }
  EXPECT_EQ(rows, 5 * 3);  // five noise levels, three estimators
  std::ifstream svg(dir + "/motion.svg");
  std::string first;
  ASSERT_TRUE(std::getline(svg, first));
  EXPECT_EQ(first.rfind("<svg", 0), 0u);
}

}  // namespace
}  // namespace lscal
