// `sightline explore --save-log` and `sightline backend`: the back end run
// again offline on the saved run gives explore's own back-end result (up to
// the saved log's millimetre ranges), at the end and at a given distance;
// its settings reach the back end; a run that cannot be replayed, or whose
// files are damaged, is an error naming the file (and the line).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/cli_runner.h"
#include "tests/support/test_support.h"
#include "tools/sightline/backend.h"
#include "tools/sightline/command.h"

namespace sightline::cli {
namespace {

namespace fs = std::filesystem;

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void WriteFile(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

std::string World() { return testing::DataPath("worlds/loop/world.yaml"); }

// One saved explore run on the loop world, shared by the tests below.
const std::string& SavedRun() {
  static const std::string dir = [] {
    const std::string out = testing::ScratchDir() + "/backend_saved_run";
    const testing::CliResult r =
        testing::RunCli({"explore", "--world", World(), "--strategy", "nearest-frontier",
                         "--max-distance", "100", "--particles", "10", "--threads", "1",
                         "--laser-graph-at", "60", "--save-log", "--out", out});
    EXPECT_EQ(r.code, kExitOk) << r.err;
    return out;
  }();
  return dir;
}

// A copy of the saved run to damage.
std::string CopyOfRun(const std::string& name) {
  const std::string dir = testing::ScratchDir() + "/" + name;
  fs::remove_all(dir);
  fs::copy(SavedRun(), dir, fs::copy_options::recursive);
  return dir;
}

// The back end's figures, offline against explore's: the same keyframes and
// loop-closure decisions, the map error to the millimetre rounding of the
// saved ranges, the cameras (detections and fixes are saved exactly) to a
// micrometre.
void ExpectSameBackEnd(const nlohmann::json& run, const nlohmann::json& offline) {
  for (const char* k : {"keyframes", "attempts", "accepted", "agreed", "refused_score",
                        "refused_ambiguous", "refused_reciprocal", "refused_unsupported",
                        "rejected_inconsistent", "visits_per_attempt", "cameras_mapped"}) {
    EXPECT_EQ(offline[k], run[k]) << k;
  }
  EXPECT_NEAR(offline["map_error"].get<double>(), run["map_error"].get<double>(), 1e-3);
  EXPECT_NEAR(offline["explored_fraction"].get<double>(), run["explored_fraction"].get<double>(),
              1e-3);
  EXPECT_NEAR(offline["max_pose_error_m"].get<double>(), run["max_pose_error_m"].get<double>(),
              1e-3);
  EXPECT_NEAR(offline["camera_median_error_m"].get<double>(),
              run["camera_median_error_m"].get<double>(), 1e-6);
}

TEST(CliBackend, ExploreSavesTheRunAndTheBackEndRunsAgainOfflineWithTheSameResult) {
  const std::string run = SavedRun();
  const nlohmann::json s = ReadJson(run + "/summary.json");
  ASSERT_TRUE(s["saved_log"].is_object()) << s["saved_log"];
  ASSERT_TRUE(s["laser_graph"].is_object());
  EXPECT_GT(s["laser_graph"]["keyframes"].get<int>(), 50);
  for (const char* f : {"run.log.gz", "ekf_pose_fixes.txt"}) {
    EXPECT_TRUE(fs::exists(run + "/" + f)) << f;
  }
  // The saved log is a run log the other commands read: calibrate finds the
  // cameras explore mapped.
  const std::string cal = testing::ScratchDir() + "/backend_calibrate";
  const testing::CliResult c =
      testing::RunCli({"calibrate", "--log", run + "/run.log.gz", "--out", cal});
  ASSERT_EQ(c.code, kExitOk) << c.err;
  EXPECT_TRUE(fs::exists(cal + "/cameras.yaml"));

  const std::string out = testing::ScratchDir() + "/backend_end";
  const testing::CliResult r = testing::RunCli(
      {"backend", "--run", run, "--world", World(), "--threads", "1", "--out", out});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  const nlohmann::json b = ReadJson(out + "/backend.json");
  EXPECT_EQ(b["strategy"], "nearest-frontier");
  EXPECT_TRUE(b["laser_graph"]["up_to_m"].is_null());
  ExpectSameBackEnd(s["laser_graph"], b["laser_graph"]);
  for (const char* f : {"map_smoothed.yaml", "map_smoothed.pgm", "trajectory_smoothed.tum",
                        "cameras_smoothed.yaml"}) {
    EXPECT_TRUE(fs::exists(out + "/" + f)) << f;
  }
  // Same trajectory, pose by pose (keyframe times are saved exactly).
  const std::vector<io::StampedPose2> a = io::ReadTumTrajectory2d(run + "/trajectory_smoothed.tum");
  const std::vector<io::StampedPose2> o = io::ReadTumTrajectory2d(out + "/trajectory_smoothed.tum");
  ASSERT_EQ(a.size(), o.size());
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].time_s, o[i].time_s) << i;
    ASSERT_TRUE(testing::Pose2Near(a[i].pose, o[i].pose, 1e-3, 1e-3)) << i;
  }
}

TEST(CliBackend, AtADistanceAndWithOtherVisitsAsExploreWouldRunIt) {
  const std::string run = SavedRun();
  const nlohmann::json s = ReadJson(run + "/summary.json");
  ASSERT_TRUE(s["laser_graph_at"].is_object());
  const std::string out = testing::ScratchDir() + "/backend_at";
  const testing::CliResult r = testing::RunCli(
      {"backend", "--run", run, "--world", World(), "--at", "60", "--threads", "1", "--out", out});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  const nlohmann::json b = ReadJson(out + "/backend.json")["laser_graph"];
  EXPECT_EQ(b["up_to_m"].get<double>(), 60.0);
  ExpectSameBackEnd(s["laser_graph_at"], b);
  EXPECT_LT(b["keyframes"].get<int>(), s["laser_graph"]["keyframes"].get<int>());
  EXPECT_TRUE(fs::exists(out + "/map_smoothed_at.yaml"));

  // One visit per attempt: the setting reaches the back end, which then
  // makes no more attempts than with three.
  const std::string one = testing::ScratchDir() + "/backend_one_visit";
  const testing::CliResult v = testing::RunCli({"backend", "--run", run, "--world", World(),
                                                "--visits", "1", "--threads", "1", "--out", one});
  ASSERT_EQ(v.code, kExitOk) << v.err;
  const nlohmann::json g = ReadJson(one + "/backend.json")["laser_graph"];
  EXPECT_EQ(g["visits_per_attempt"], 1);
  EXPECT_LE(g["attempts"].get<int>(), s["laser_graph"]["attempts"].get<int>());
  EXPECT_EQ(g["keyframes"], s["laser_graph"]["keyframes"]);

  // Cameras in the graph are on by default; this run closes no loop its
  // filter missed, so they stayed out, and turning them off changes nothing.
  EXPECT_EQ(s["laser_graph"]["cameras_in_graph"], true);
  EXPECT_EQ(s["laser_graph"]["cameras_used"], false);
  const std::string off = testing::ScratchDir() + "/backend_no_cameras";
  const testing::CliResult n = testing::RunCli({"backend", "--run", run, "--world", World(),
                                                "--no-cameras", "--threads", "1", "--out", off});
  ASSERT_EQ(n.code, kExitOk) << n.err;
  const nlohmann::json c = ReadJson(off + "/backend.json")["laser_graph"];
  EXPECT_EQ(c["cameras_in_graph"], false);
  ExpectSameBackEnd(s["laser_graph"], c);
}

TEST(CliBackend, ARunWithoutItsSavedLogIsAnErrorSayingHowToKeepIt) {
  const std::string dir = CopyOfRun("backend_no_log");
  fs::remove(dir + "/run.log.gz");
  const testing::CliResult r =
      testing::RunCli({"backend", "--run", dir, "--world", World(), "--out", dir + "/again"});
  EXPECT_EQ(r.code, kExitInputError);
  EXPECT_NE(r.err.find("run.log.gz"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--save-log"), std::string::npos) << r.err;
}

TEST(CliBackend, ATruncatedFixesFileNamesItsLastLine) {
  const std::string dir = CopyOfRun("backend_truncated_fixes");
  std::string text = ReadFile(dir + "/ekf_pose_fixes.txt");
  ASSERT_GT(text.size(), 200u);
  // Cut the file in the middle of its last line.
  text.resize(text.size() - 20);
  int lines = 0;
  for (char ch : text) lines += ch == '\n' ? 1 : 0;
  WriteFile(dir + "/ekf_pose_fixes.txt", text);
  const testing::CliResult r =
      testing::RunCli({"backend", "--run", dir, "--world", World(), "--out", dir + "/again"});
  EXPECT_EQ(r.code, kExitInputError);
  EXPECT_NE(r.err.find("ekf_pose_fixes.txt:" + std::to_string(lines + 1) + ":"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("truncated"), std::string::npos) << r.err;
}

TEST(CliBackend, FixesOfAnotherRunDoNotFitTheLog) {
  // Every fix shifted by half a filter step: none falls on a scan.
  const std::string dir = CopyOfRun("backend_foreign_fixes");
  std::vector<exploration::EkfPoseFix> fixes = ReadEkfPoseFixes(dir + "/ekf_pose_fixes.txt");
  ASSERT_GT(fixes.size(), 10u);
  for (exploration::EkfPoseFix& f : fixes) f.time_s += 0.05;
  WriteEkfPoseFixes(fixes, dir + "/ekf_pose_fixes.txt");
  const testing::CliResult r =
      testing::RunCli({"backend", "--run", dir, "--world", World(), "--out", dir + "/again"});
  EXPECT_EQ(r.code, kExitInputError);
  EXPECT_NE(r.err.find("does not fit together"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("matches no scan"), std::string::npos) << r.err;
}

TEST(CliBackend, ARunThatCannotBeReplayedSaysWhy) {
  const std::string dir = CopyOfRun("backend_other_ekf_motion");
  nlohmann::json s = ReadJson(dir + "/summary.json");
  s["ekf_motion"] = "odometry";
  WriteFile(dir + "/summary.json", s.dump(2));
  testing::CliResult r =
      testing::RunCli({"backend", "--run", dir, "--world", World(), "--out", dir + "/again"});
  EXPECT_EQ(r.code, kExitInputError);
  EXPECT_NE(r.err.find("--ekf-motion odometry"), std::string::npos) << r.err;

  // The run's world named relative to a directory the user is not in.
  s["ekf_motion"] = "fix";
  s["world"] = "no/such/world.yaml";
  WriteFile(dir + "/summary.json", s.dump(2));
  r = testing::RunCli({"backend", "--run", dir, "--out", dir + "/again"});
  EXPECT_EQ(r.code, kExitInputError);
  EXPECT_NE(r.err.find("give --world"), std::string::npos) << r.err;

  // Not a summary at all.
  WriteFile(dir + "/summary.json", "{\"world\": 3");
  r = testing::RunCli({"backend", "--run", dir, "--world", World(), "--out", dir + "/again"});
  EXPECT_EQ(r.code, kExitInputError);
  EXPECT_NE(r.err.find("summary.json"), std::string::npos) << r.err;
}

TEST(EkfPoseFixes, RoundTripExactlyAndRejectBadLines) {
  std::vector<exploration::EkfPoseFix> fixes(2);
  fixes[0].time_s = 0.2;
  fixes[0].odometry = Pose2(1.0 / 3.0, -2.5, 0.1);
  fixes[0].pose_map_robot = Pose2(0.7, 1e-9, -3.1);
  fixes[0].covariance << 0.01, 0.002, 0.0001, 0.002, 0.02, -0.0003, 0.0001, -0.0003, 0.004;
  fixes[1] = fixes[0];
  fixes[1].time_s = 0.4;
  fixes[1].pose_map_robot = Pose2(M_PI, std::exp(1.0), 2.0 / 7.0);
  const std::string path = testing::ScratchDir() + "/fixes_round_trip.txt";
  WriteEkfPoseFixes(fixes, path);
  const std::vector<exploration::EkfPoseFix> back = ReadEkfPoseFixes(path);
  ASSERT_EQ(back.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back[i].time_s, fixes[i].time_s);
    EXPECT_EQ(back[i].odometry.x, fixes[i].odometry.x);
    EXPECT_EQ(back[i].odometry.yaw, fixes[i].odometry.yaw);
    EXPECT_EQ(back[i].pose_map_robot.x, fixes[i].pose_map_robot.x);
    EXPECT_EQ(back[i].pose_map_robot.y, fixes[i].pose_map_robot.y);
    EXPECT_EQ(back[i].pose_map_robot.yaw, fixes[i].pose_map_robot.yaw);
    EXPECT_EQ(back[i].covariance, fixes[i].covariance);
  }
  const std::string good = "0.2 0 0 0 1 2 0.1 0.01 0 0 0.01 0 0.001\n";
  const auto error_of = [](const std::string& name, const std::string& text) {
    const std::string p = testing::WriteScratchFile(name, text);
    try {
      ReadEkfPoseFixes(p);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error_of("fixes_nan.txt", good + "0.4 0 0 0 nan 2 0.1 0.01 0 0 0.01 0 0.001\n")
                .find("fixes_nan.txt:2:"),
            std::string::npos);
  EXPECT_NE(error_of("fixes_short.txt", "# header\n" + good + "0.4 0 0 0 1 2\n")
                .find("fixes_short.txt:3: pose fix: expected 13 fields"),
            std::string::npos);
  EXPECT_NE(error_of("fixes_cov.txt", "0.2 0 0 0 1 2 0.1 0.01 0 0 -0.01 0 0.001\n")
                .find("not positive definite"),
            std::string::npos);
  EXPECT_NE(error_of("fixes_back.txt", good + "0.1 0 0 0 1 2 0.1 0.01 0 0 0.01 0 0.001\n")
                .find("before the previous fix"),
            std::string::npos);
}

}  // namespace
}  // namespace sightline::cli
