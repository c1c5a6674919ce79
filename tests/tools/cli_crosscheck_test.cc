// `sightline crosscheck` driven in-process: a simulated hospital run (the
// first stretch of the demo drive) cross-checked against its true trajectory;
// the same run with 10 % long odometry; bad input.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "frontends/io/cameras_yaml.h"
#include "frontends/io/carmen.h"
#include "tests/support/cli_runner.h"
#include "tests/support/test_support.h"
#include "tools/sightline/command.h"

namespace sightline::cli {
namespace {

using Result = testing::CliResult;
Result Sightline(std::vector<std::string> args) { return testing::RunCli(std::move(args)); }

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

std::vector<std::string> ReadLines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

void WriteLines(const std::string& path, const std::vector<std::string>& lines) {
  std::ofstream out(path);
  for (const std::string& l : lines) out << l << "\n";
}

// From the lobby down the west corridor past cam01 and cam02 to cam03 (about
// 30 m, 70 s); the other cameras stay unseen.
class CrosscheckCliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(testing::ScratchDir());
    std::ofstream(*dir_ + "/path.txt") << "-4.5 9.5\n-4.4 4.5\n-4.9 -16.0\n";
    const Result s = Sightline({"simulate", "--world", World(), "--path", *dir_ + "/path.txt",
                                "--seed", "3", "--no-laser", "--out", *dir_ + "/run.log"});
    ASSERT_EQ(s.code, 0) << s.err;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string World() { return testing::DataPath("worlds/hospital/world.yaml"); }
  static std::string Log() { return *dir_ + "/run.log"; }
  static std::string Truth() { return *dir_ + "/run.truth.tum"; }
  static std::string Dir() { return *dir_; }
  static std::string* dir_;
};
std::string* CrosscheckCliTest::dir_ = nullptr;

TEST_F(CrosscheckCliTest, WritesTheComparisonAndAddsItToTheCalibrationReport) {
  const std::string out = Dir() + "/cc";
  const Result r = Sightline({"crosscheck", "--log", Log(), "--out", out, "--trajectory", Truth()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("cameras: 3 compared, 0 beyond 3 sigma"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("camera errors vs truth"), std::string::npos) << r.out;

  const auto j = ReadJson(out + "/crosscheck.json");
  EXPECT_NEAR(j["thresholds"]["camera_mahalanobis_sq"].get<double>(), 20.06, 0.01);
  EXPECT_NEAR(j["thresholds"]["pose_mahalanobis_sq"].get<double>(), 14.16, 0.01);
  EXPECT_EQ(j["thresholds"]["probability"], 0.9973);
  const auto& sm = j["smoother"];
  EXPECT_EQ(sm["termination"], "CONVERGENCE") << sm.dump(2);
  EXPECT_TRUE(sm["covariances"].get<bool>());
  EXPECT_EQ(sm["motion_input"], "odometry");
  EXPECT_EQ(sm["noise"]["odometry_alphas"], nlohmann::json({0.03, 0.005, 0.03, 0.005}));
  EXPECT_EQ(sm["noise"]["pixel_stddev_px"], 0.5);
  EXPECT_GT(sm["corner_factors"].get<int>(), 100);
  EXPECT_EQ(sm["odometry_factors"].get<int>() + 1, sm["keyframes"].get<int>());
  EXPECT_EQ(sm["detections_skipped"], 0);
  // The noise model fits: final cost near its degrees of freedom.
  EXPECT_LT(sm["final_cost"].get<double>(), 1.2 * 2 * sm["corner_factors"].get<double>() +
                                                3.0 * sm["odometry_factors"].get<double>());

  ASSERT_EQ(j["cameras"].size(), 10u);
  int compared = 0;
  for (const auto& c : j["cameras"]) {
    SCOPED_TRACE(c.dump());
    if (c["difference"].is_null()) {
      EXPECT_FALSE(c["ekf"]["calibrated"].get<bool>());
      EXPECT_FALSE(c["smoother"]["estimated"].get<bool>());
      continue;
    }
    ++compared;
    EXPECT_FALSE(c["flagged"].get<bool>());
    EXPECT_EQ(c["difference"]["vector"].size(), 6u);
    EXPECT_LT(c["difference"]["mahalanobis_sq"].get<double>(), 20.06);
    EXPECT_NEAR(c["difference"]["mahalanobis"].get<double>(),
                std::sqrt(c["difference"]["mahalanobis_sq"].get<double>()), 1e-9);
    EXPECT_EQ(c["smoother"]["sigma_position_m"].size(), 3u);
    EXPECT_EQ(c["ekf"]["sigma_rotation_deg"].size(), 3u);
    EXPECT_LT(c["smoother"]["final_rms_px"].get<double>(), 1.0);
    // Both against the truth the log carries (decimetres: wheel odometry).
    EXPECT_LT(c["truth"]["ekf_position_error_m"].get<double>(), 1.0);
    EXPECT_LT(c["truth"]["smoother_position_error_m"].get<double>(), 1.0);
  }
  EXPECT_EQ(compared, 3);
  EXPECT_EQ(j["cameras_compared"], 3);
  EXPECT_TRUE(j["cameras_flagged"].empty());

  const auto& t = j["trajectory"];
  EXPECT_EQ(t["file"], Truth());
  EXPECT_TRUE(t["independent"].get<bool>());
  EXPECT_EQ(t["keyframes_compared"], sm["keyframes"]);
  EXPECT_GT(t["with_covariance"].get<int>(), 20);
  EXPECT_EQ(t["poses_flagged"], 0);
  EXPECT_FALSE(t["flagged"].get<bool>());
  EXPECT_LE(t["translation_mean_m"].get<double>(), t["translation_max_m"].get<double>());
  EXPECT_EQ(t["poses"].size(), t["keyframes_compared"].get<size_t>());
  EXPECT_EQ(t["poses"][0].size(), 4u);  // time, m, deg, Mahalanobis^2
  EXPECT_FALSE(j["flags"]["any"].get<bool>());
  // The true trajectory compared with the smoother's keyframes is the
  // smoother's error; the trajectory's own error is zero.
  const auto& truth = j["errors_vs_truth"];
  EXPECT_NEAR(truth["keyframes"]["smoother"]["translation_m"]["mean"].get<double>(),
              t["translation_mean_m"].get<double>(), 1e-9);
  EXPECT_LT(truth["keyframes"]["trajectory"]["translation_m"]["max"].get<double>(), 1e-9);
  EXPECT_EQ(truth["cameras"]["ekf"]["position_m"]["count"], 3);
  EXPECT_EQ(truth["cameras"]["smoother"]["position_m"]["count"], 3);

  // The calibration report is calibrate's, with the comparison added.
  const auto report = ReadJson(out + "/report.json");
  EXPECT_EQ(report["cameras_calibrated"], 3);
  ASSERT_TRUE(report.contains("crosscheck"));
  EXPECT_EQ(report["crosscheck"]["cameras"], j["cameras"]);
  EXPECT_FALSE(report["crosscheck"]["trajectory"].contains("poses"));
  // The smoother's cameras as a cameras.yaml.
  const std::vector<io::CameraRecord> cameras = io::ReadCamerasYaml(out + "/cameras_smoother.yaml");
  ASSERT_EQ(cameras.size(), 10u);
  int seen = 0;
  for (const io::CameraRecord& c : cameras) {
    if (!c.seen) continue;
    ++seen;
    EXPECT_TRUE(c.covariance.has_value()) << c.camera.id;
  }
  EXPECT_EQ(seen, 3);
  EXPECT_TRUE(std::filesystem::exists(out + "/trajectory_smoother.tum"));
}

// The odometry 10 % long: the smoother's keyframes leave the (true)
// trajectory by more than their marginals allow.
TEST_F(CrosscheckCliTest, FlagsABiasedOdometry) {
  RunLog log = io::ReadCarmenLog(Log());
  const RunLog original = log;
  Pose2 pose = log.odometry.front().pose_odom_robot;
  for (size_t k = 1; k < log.odometry.size(); ++k) {
    const Pose2 step =
        Between(original.odometry[k - 1].pose_odom_robot, original.odometry[k].pose_odom_robot);
    pose = pose * Pose2(1.1 * step.x, 1.1 * step.y, step.yaw);
    log.odometry[k].pose_odom_robot = pose;
  }
  const std::string biased = Dir() + "/biased.log";
  io::WriteCarmenLog(log, biased);
  const std::string out = Dir() + "/cc_biased";
  const Result r =
      Sightline({"crosscheck", "--log", biased, "--out", out, "--trajectory", Truth()});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = ReadJson(out + "/crosscheck.json");
  EXPECT_TRUE(j["flags"]["any"].get<bool>()) << r.out;
  EXPECT_GT(j["trajectory"]["poses_flagged"].get<int>(), 0) << r.out;
  EXPECT_FALSE(j["trajectory"]["flagged_times_s"].empty());
}

// Bad input: a file:line error and exit 1, never a crash.
TEST_F(CrosscheckCliTest, BadInputNamesTheFileAndLine) {
  std::vector<std::string> lines = ReadLines(Log());
  size_t at = 0;
  for (size_t i = 0; i < lines.size() && at == 0; ++i) {
    if (lines[i].rfind("SL_DETECTION", 0) == 0) at = i;
  }
  ASSERT_GT(at, 0u);
  // A detection by a camera the log does not declare.
  std::vector<std::string> stranger = lines;
  stranger[at].replace(stranger[at].find("cam"), 5, "cam99");
  WriteLines(Dir() + "/stranger.log", stranger);
  Result r = Sightline({"crosscheck", "--log", Dir() + "/stranger.log", "--out", Dir() + "/x"});
  EXPECT_EQ(r.code, kExitInputError);
  EXPECT_NE(r.err.find("stranger.log:" + std::to_string(at + 1) + ":"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("cam99"), std::string::npos) << r.err;

  // A log cut off in the middle of a line.
  std::vector<std::string> truncated(lines.begin(), lines.begin() + static_cast<long>(at) + 1);
  truncated.back() = truncated.back().substr(0, truncated.back().size() / 2);
  WriteLines(Dir() + "/truncated.log", truncated);
  r = Sightline({"crosscheck", "--log", Dir() + "/truncated.log", "--out", Dir() + "/x"});
  EXPECT_EQ(r.code, kExitInputError);
  EXPECT_NE(r.err.find("truncated.log:" + std::to_string(at + 1) + ":"), std::string::npos)
      << r.err;

  // A trajectory whose time goes backwards, and one that is not TUM at all.
  const std::string backwards =
      testing::WriteScratchFile("backwards.tum", "1.0 0 0 0 0 0 0 1\n0.5 0 0 0 0 0 0 1\n");
  r = Sightline({"crosscheck", "--log", Log(), "--out", Dir() + "/x", "--trajectory", backwards});
  EXPECT_EQ(r.code, kExitInputError);
  EXPECT_NE(r.err.find("backwards.tum:2:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("must not decrease"), std::string::npos) << r.err;
  const std::string garbage = testing::WriteScratchFile("garbage.tum", "1.0 0 0 zero\n");
  r = Sightline({"crosscheck", "--log", Log(), "--out", Dir() + "/x", "--trajectory", garbage});
  EXPECT_EQ(r.code, kExitInputError);
  EXPECT_NE(r.err.find("garbage.tum:1:"), std::string::npos) << r.err;

  // Command-line errors.
  EXPECT_EQ(Sightline({"crosscheck", "--out", Dir() + "/x"}).code, kExitUsage);
  EXPECT_EQ(Sightline({"crosscheck", "--log", Log(), "--out", Dir() + "/x", "--loss", "l2"}).code,
            kExitUsage);
  r = Sightline({"crosscheck", "--log", Log(), "--out", Dir() + "/x", "--motion", "trajectory"});
  EXPECT_EQ(r.code, kExitInputError);
  EXPECT_NE(r.err.find("--motion trajectory needs --trajectory"), std::string::npos) << r.err;
}

// --motion trajectory: both estimators take the trajectory as their motion
// input (the trajectory comparison is then not independent).
TEST_F(CrosscheckCliTest, TrajectoryAsTheMotionInputOfBoth) {
  const std::string out = Dir() + "/cc_motion";
  const Result r = Sightline({"crosscheck", "--log", Log(), "--out", out, "--trajectory", Truth(),
                              "--motion", "trajectory"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = ReadJson(out + "/crosscheck.json");
  EXPECT_FALSE(j["trajectory"]["independent"].get<bool>());
  EXPECT_EQ(j["smoother"]["noise"]["odometry_alphas"], nlohmann::json({1e-5, 1e-7, 1e-4, 1e-6}));
  EXPECT_EQ(ReadJson(out + "/report.json")["noise"]["odometry_source"], "--trajectory-alphas");
  // With the true motion both put the cameras at centimetres.
  EXPECT_LT(j["errors_vs_truth"]["cameras"]["ekf"]["position_m"]["max"].get<double>(), 0.05);
  EXPECT_LT(j["errors_vs_truth"]["cameras"]["smoother"]["position_m"]["max"].get<double>(), 0.05);
  EXPECT_FALSE(j["flags"]["any"].get<bool>());
}

}  // namespace
}  // namespace sightline::cli
