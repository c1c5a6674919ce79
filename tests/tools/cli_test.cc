// Drives the `sightline` tool in-process, as a user would from the shell.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "frontends/io/carmen.h"
#include "tests/support/cli_runner.h"
#include "tests/support/test_support.h"
#include "tools/sightline/command.h"

namespace sightline::cli {
namespace {

using Result = testing::CliResult;
using testing::RunCli;

const std::vector<std::string> kCommands = {"simulate",  "world",      "check",      "slam",
                                            "eval",      "detect",     "intrinsics", "calibrate",
                                            "posegraph", "crosscheck", "explore",    "report"};

TEST(Cli, HelpListsEverySubcommand) {
  const Result r = RunCli({"--help"});
  EXPECT_EQ(r.code, 0);
  for (const std::string& c : kCommands) EXPECT_NE(r.out.find(c), std::string::npos) << c;
}

TEST(Cli, EverySubcommandHasHelp) {
  for (const std::string& c : kCommands) {
    const Result r = RunCli({c, "--help"});
    EXPECT_EQ(r.code, 0) << c;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << c << ": " << r.out;
  }
}

TEST(Cli, UnknownSubcommandAndMissingOptionAreUsageErrors) {
  EXPECT_EQ(RunCli({"fly"}).code, kExitUsage);
  EXPECT_EQ(RunCli({}).code, kExitUsage);
  const Result r = RunCli({"simulate", "--seed", "3"});
  EXPECT_EQ(r.code, kExitUsage);
  EXPECT_NE(r.err.find("--world"), std::string::npos) << r.err;
}

TEST(Cli, EvalRelationsScoresMitCsailRawOdometry) {
  const std::string csv = testing::ScratchDir() + "/per_relation.csv";
  const Result r =
      RunCli({"eval", "relations", "--trajectory", testing::DataPath("slam/mit-csail.clf.gz"),
              "--relations", testing::DataPath("slam/mit-csail.relations"), "--per-relation", csv});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["relations"], 1172);
  EXPECT_EQ(j["used"], 1172);
  EXPECT_EQ(j["skipped"], 0);
  EXPECT_EQ(j["corrected_by_odometry"], 0);
  // data/slam: 1.681 ± 5.292 m (population std; metricEvaluator's n - 1
  // gives 5.294), max 22.97, 5.07 ± 8.24 deg (tests/tools/eval_test.cc).
  EXPECT_NEAR(j["trans_m"]["mean"].get<double>(), 1.681, 0.0005);
  EXPECT_NEAR(j["trans_m"]["std"].get<double>(), 5.294, 0.0005);
  EXPECT_NEAR(j["trans_m"]["max"].get<double>(), 22.97, 0.005);
  EXPECT_NEAR(j["trans_sq_m2"]["mean"].get<double>(), 30.8, 0.05);
  EXPECT_NEAR(j["rot_deg"]["mean"].get<double>(), 5.07, 0.005);
  EXPECT_NEAR(j["rot_deg"]["std"].get<double>(), 8.24, 0.005);
  EXPECT_EQ(j["rot_sq_deg2"]["count"], 1172);
  EXPECT_NE(r.err.find("translational 1.681 ± 5.294 m"), std::string::npos) << r.err;
  std::ifstream in(csv);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "line,t1_s,t2_s,status,trans_m,rot_deg,corrected_by_odometry");
  int rows = 0;
  for (std::string line; std::getline(in, line);) ++rows;
  EXPECT_EQ(rows, 1172);

  // A trajectory in another time base matches nothing: an error, not zeros.
  const Result off = RunCli(
      {"eval", "relations", "--trajectory", testing::DataPath("slam/mit-csail.clf.gz"),
       "--relations", testing::DataPath("slam/mit-csail.relations"), "--time-offset", "1e6"});
  EXPECT_EQ(off.code, kExitInputError);
  EXPECT_NE(off.err.find("none of the 1172 relations"), std::string::npos) << off.err;
}

TEST(Cli, CheckReportsFileLineAndProblem) {
  const std::string bad = testing::WriteScratchFile(
      "bad.g2o", "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nEDGE_SE2 0 1 1 0 0 1 0 0 1 0\n");
  const Result r = RunCli({"check", bad});
  EXPECT_EQ(r.code, kExitInputError);
  EXPECT_NE(r.err.find(bad + ":3:"), std::string::npos) << r.err;
  const Result ok = RunCli({"check", testing::DataPath("maps/hospital/hospital.yaml")});
  EXPECT_EQ(ok.code, 0) << ok.err;
  const auto j = nlohmann::json::parse(ok.out);
  EXPECT_EQ(j[0]["format"], "map");
  EXPECT_EQ(j[0]["cells"][0], 531);
}

TEST(Cli, GenerateWorldThenSimulateWritesLogAndTruth) {
  const std::string dir = testing::ScratchDir();
  const Result g = RunCli({"world", "generate", "--kind", "loop", "--out", dir + "/loop"});
  ASSERT_EQ(g.code, 0) << g.err;
  const Result info = RunCli({"world", "info", dir + "/loop/world.yaml"});
  ASSERT_EQ(info.code, 0) << info.err;
  const auto world = nlohmann::json::parse(info.out);
  ASSERT_GT(world["cameras"].size(), 0u);

  // A short drive from the start pose along the loop's first corridor.
  const double x0 = world["start"][0], y0 = world["start"][1], yaw0 = world["start"][2];
  std::ofstream(dir + "/path.txt")
      << "# test path\n"
      << x0 + 4.0 * std::cos(yaw0) << " " << y0 + 4.0 * std::sin(yaw0) << "\n";
  const std::string log_path = dir + "/out/run.log";
  const Result s = RunCli({"simulate", "--world", dir + "/loop/world.yaml", "--path",
                           dir + "/path.txt", "--seed", "5", "--out", log_path});
  ASSERT_EQ(s.code, 0) << s.err;
  const auto summary = nlohmann::json::parse(s.out);
  EXPECT_NEAR(summary["distance_m"].get<double>(), 4.0, 0.05);
  EXPECT_GT(summary["scans"].get<int>(), 0);
  for (const char* f : {"run.truth.tum", "run.odom.tum", "run.cameras_true.yaml"}) {
    EXPECT_TRUE(std::filesystem::exists(dir + "/out/" + f)) << f;
  }
  const RunLog log = io::ReadCarmenLog(log_path);
  EXPECT_EQ(log.scans.size(), summary["scans"].get<size_t>());
  EXPECT_EQ(log.detections.size(), summary["detections"].get<size_t>());
  EXPECT_EQ(log.true_camera_poses.size(), world["cameras"].size());
}

TEST(Cli, SlamWritesMapTrajectoryForEveryScanCorrectedLogAndEntropy) {
  const std::string dir = testing::ScratchDir();
  ASSERT_EQ(RunCli({"world", "generate", "--kind", "loop", "--out", dir + "/loop"}).code, 0);
  const auto world = nlohmann::json::parse(RunCli({"world", "info", dir + "/loop/world.yaml"}).out);
  const double x0 = world["start"][0], y0 = world["start"][1], yaw0 = world["start"][2];
  std::ofstream(dir + "/path.txt")
      << x0 + 6.0 * std::cos(yaw0) << " " << y0 + 6.0 * std::sin(yaw0) << "\n";
  ASSERT_EQ(RunCli({"simulate", "--world", dir + "/loop/world.yaml", "--path", dir + "/path.txt",
                    "--no-cameras", "--laser-format", "flaser", "--out", dir + "/run.log"})
                .code,
            0);
  const Result r = RunCli({"slam", "--log", dir + "/run.log", "--particles", "4", "--threads", "1",
                           "--out", dir + "/slam"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto summary = nlohmann::json::parse(r.out);
  const RunLog log = io::ReadCarmenLog(dir + "/run.log");
  EXPECT_EQ(summary["scans"].get<size_t>(), log.scans.size());
  EXPECT_GT(summary["processed_scans"].get<int>(), 5);
  EXPECT_EQ(summary["corrected_log_format"], "FLASER");
  // A pose for every scan, in the TUM trajectory and in the corrected log.
  std::ifstream tum(dir + "/slam/trajectory.tum");
  size_t poses = 0;
  for (std::string line; std::getline(tum, line);) poses += !line.empty() && line[0] != '#';
  EXPECT_EQ(poses, log.scans.size());
  EXPECT_EQ(io::ReadCarmenLog(dir + "/slam/corrected.clf").scans.size(), log.scans.size());
  // One entropy row per update, the map entropy falling as the corridor is seen.
  std::ifstream csv(dir + "/slam/entropy.csv");
  std::vector<double> map_entropy;
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "time_s,scan,update,neff,resampled,map_entropy,trajectory_entropy,joint_entropy");
  while (std::getline(csv, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    ASSERT_EQ(f.size(), 8u) << line;
    map_entropy.push_back(std::stod(f[5]));
  }
  EXPECT_EQ(static_cast<int>(map_entropy.size()), summary["processed_scans"].get<int>());
  EXPECT_LT(map_entropy.back(), map_entropy.front());
  EXPECT_TRUE(std::filesystem::exists(dir + "/slam/map.pgm"));
}

TEST(Cli, SimulateIntoAWallKeepsTheRunSoFar) {
  const std::string dir = testing::ScratchDir();
  ASSERT_EQ(RunCli({"world", "generate", "--kind", "corridor", "--out", dir + "/c"}).code, 0);
  const auto world = nlohmann::json::parse(RunCli({"world", "info", dir + "/c/world.yaml"}).out);
  const double x0 = world["start"][0], y0 = world["start"][1];
  // First waypoint is fine, the second is 50 m sideways: through a wall.
  std::ofstream(dir + "/path.txt") << x0 + 1.0 << " " << y0 << "\n"
                                   << x0 + 1.0 << " " << y0 + 50.0 << "\n";
  const Result s = RunCli({"simulate", "--world", dir + "/c/world.yaml", "--path",
                           dir + "/path.txt", "--out", dir + "/run.log"});
  EXPECT_EQ(s.code, kExitInputError);
  EXPECT_NE(s.err.find("waypoint 2"), std::string::npos) << s.err;
  const RunLog log = io::ReadCarmenLog(dir + "/run.log");
  EXPECT_GT(log.odometry.size(), 5u);
}

}  // namespace
}  // namespace sightline::cli
