// The headless runner, `quadlab run` (server/cli_run.cpp), called in-process.
#include "cli_run.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "codec.hpp"
#include "sim.hpp"

// quadlab::cli_run_test: a unity build puts several test files in one translation unit.
namespace quadlab::cli_run_test {
namespace {

std::string TempPath(const char* ext) {
  std::string p = ::testing::TempDir();
  p += "quadlab_cli_";
  p += std::to_string(::getpid());
  p += ext;
  return p;
}

std::string ReadFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

TEST(CliRunTest, BadArgumentsExitWith2) {
  const std::vector<std::vector<std::string>> bad = {
      {"--bogus"},
      {"--scenario", "nope"},
      {"--controllers", "pid-adrc,nope"},
      {"--duration", "abc"},
      {"--duration", "-1"},
      {"--duration"},  // missing value
      {"--seed", "-3"},
      {"--format", "xml"},
      {"--set", "adrc.roll.beta1=-5"},
      {"--set", "nope=1"},
      {"--set", "noequals"},
      {"--disturbance", "{\"kind\":\"step\"}"},  // no channel
      {"--disturbance", "{broken"},
      {"--dt", "0.5"},
      {"--sample-period", "0.0015"},  // not a multiple of dt
      {"--seeds", "0"},
      {"--uncertainty", "mass=0.1"},  // without --seeds
      {"--uncertainty", "spin=0.1", "--seeds", "2"},
      {"--sweep", "pid.x.kp=0.5,abc"},
      {"--sweep", "nope=1,2"},
  };
  for (const auto& args : bad) EXPECT_EQ(RunMain(args), 2) << args[0];
}

// The usage text gives a range for the fields that have one (numbers, widths) and for no other:
// a name, a list or a switch once read "(in [0, 0])".
TEST(CliRunTest, UsageGivesRangesOnlyWhereThereIsOne) {
  ::testing::internal::CaptureStdout();
  EXPECT_EQ(RunMain({"--help"}), 0);
  const std::string help = ::testing::internal::GetCapturedStdout();
  EXPECT_EQ(help.find("[0, 0]"), std::string::npos) << help;
  EXPECT_NE(help.find("(in [0.0001, 0.01])"), std::string::npos) << help;  // --dt
  EXPECT_NE(help.find("(in [0, 0.5])"), std::string::npos) << help;        // --uncertainty
  EXPECT_NE(help.find("(in [0, 3600])"), std::string::npos) << help;       // --duration
}

TEST(CliRunTest, WritesCsvWithTheDocumentedColumns) {
  const std::string path = TempPath(".csv");
  ASSERT_EQ(RunMain({"--scenario", "paper-4.2", "--controllers", "pid-adrc,smc", "--duration",
                     "0.5", "--seed", "3", "--format", "csv", "--out", path, "--quiet"}),
            0);
  std::istringstream in(ReadFile(path));
  std::string header, line;
  std::getline(in, header);
  std::string expected = "t,controller";
  for (std::size_t c = 1; c < SampleColumns().size(); ++c) {
    expected += ',';
    expected += SampleColumns()[c];
  }
  expected += ",status,reason";
  EXPECT_EQ(header, expected);
  int rows = 0;
  while (std::getline(in, line)) ++rows;
  EXPECT_EQ(rows, 2 * 51);  // two vehicles, t = 0 .. 0.5 s every 10 ms
  std::remove(path.c_str());
}

TEST(CliRunTest, JsonFromTheExtensionAndSetApplies) {
  const std::string path = TempPath(".json");
  ASSERT_EQ(RunMain({"--duration", "1", "--set", "pid.z.kp=4", "--out", path, "--quiet"}), 0);
  const Json j = Json::parse(ReadFile(path));
  ASSERT_EQ(j["vehicles"].size(), 1u);
  const auto& z = j["vehicles"][0]["series"]["z"];
  const double z_fast = z.back().get<double>();
  ASSERT_EQ(RunMain({"--duration", "1", "--out", path, "--quiet"}), 0);
  const double z_default = Json::parse(ReadFile(path))["vehicles"][0]["series"]["z"].back();
  EXPECT_GT(z_fast, z_default);  // a stiffer altitude loop has climbed further after 1 s
  std::remove(path.c_str());
}

TEST(CliRunTest, SweepWritesMembersAndEnvelope) {
  const std::string path = TempPath(".json");
  ASSERT_EQ(RunMain({"--scenario", "paper-4.2", "--duration", "1", "--seeds", "3", "--uncertainty",
                     "inertia=0.2", "--threads", "2", "--out", path, "--quiet"}),
            0);
  const Json j = Json::parse(ReadFile(path));
  EXPECT_EQ(j["members"].size(), 3u);
  EXPECT_EQ(j["envelope"]["t"].size(), 11u);  // 0 .. 1 s every 0.1 s
  EXPECT_EQ(j["envelope"]["vehicles"][0]["columns"]["roll"]["p50"].size(), 11u);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace quadlab::cli_run_test
