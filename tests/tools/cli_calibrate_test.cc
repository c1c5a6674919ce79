// `sightline calibrate` driven in-process: a simulated hospital run, the same
// run with bad detections spliced in, and logs without intrinsics.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "frontends/io/cameras_yaml.h"
#include "tests/support/cli_runner.h"
#include "tests/support/test_support.h"
#include "tools/sightline/command.h"

namespace sightline::cli {
namespace {

using Result = testing::CliResult;
// Runs the tool with stdout and stderr captured.
Result Sightline(std::vector<std::string> args) { return testing::RunCli(std::move(args)); }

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

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

// A short drive in the hospital, from the lobby down the west corridor past
// cam09, cam01 and cam02 (the other seven cameras stay unseen).
class CalibrateCliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(testing::ScratchDir());
    std::ofstream(*dir_ + "/path.txt") << "-4.5 9.5\n-4.4 4.5\n-4.9 -8.0\n";
    const Result s = Sightline({"simulate", "--world", World(), "--path", *dir_ + "/path.txt",
                                "--seed", "3", "--no-laser", "--out", *dir_ + "/run.log"});
    ASSERT_EQ(s.code, 0) << s.err;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string World() { return testing::DataPath("worlds/hospital/world.yaml"); }
  static std::string Log() { return *dir_ + "/run.log"; }
  static std::string Dir() { return *dir_; }
  static std::string* dir_;
};
std::string* CalibrateCliTest::dir_ = nullptr;

TEST_F(CalibrateCliTest, CalibratesTheSeenCamerasAndListsTheUnseenOnes) {
  const std::string out = Dir() + "/calib";
  const Result r = Sightline({"calibrate", "--log", Log(), "--out", out});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto summary = nlohmann::json::parse(r.out);
  EXPECT_GE(summary["cameras_calibrated"].get<int>(), 2);
  EXPECT_EQ(summary["warnings"], 0) << r.out;

  const std::vector<io::CameraRecord> cameras = io::ReadCamerasYaml(out + "/cameras.yaml");
  ASSERT_EQ(cameras.size(), 10u);
  const auto report = ReadJson(out + "/report.json");
  int seen = 0;
  for (const io::CameraRecord& c : cameras) {
    if (!c.seen) continue;
    ++seen;
    ASSERT_TRUE(c.covariance.has_value()) << c.camera.id;
    EXPECT_GE(c.num_detections, 1) << c.camera.id;
    EXPECT_EQ(c.camera.intrinsics.width, c.camera.id == "cam05" ? 800 : 640);
  }
  EXPECT_EQ(seen, summary["cameras_calibrated"].get<int>());
  EXPECT_EQ(report["cameras_never_seen"].size(), 10u - seen);
  for (const auto& c : report["cameras"]) {
    if (c["status"] != "calibrated") {
      EXPECT_EQ(c["status"], "unseen");
      continue;
    }
    // Plumbing, not accuracy (tests/estimation/camnet checks the filter): the
    // truth fields are there and sane. The odometry of this world drifts by
    // decimetres before the first camera, so absolute errors are decimetres.
    ASSERT_TRUE(c.contains("truth")) << c.dump();
    EXPECT_LT(c["truth"]["position_error_m"].get<double>(), 1.0) << c.dump();
    EXPECT_LT(c["truth"]["rotation_error_deg"].get<double>(), 10.0) << c.dump();
    EXPECT_GT(c["truth"]["nees"].get<double>(), 0.0) << c.dump();
    EXPECT_EQ(c["sigma_position_m"].size(), 3u);
  }
  EXPECT_EQ(report["noise"]["pixel_source"], "log PARAM sim_pixel_noise_px");
  EXPECT_GT(report["filter"]["updates"].get<int>(), 20);
  EXPECT_TRUE(report["robot"].contains("nees_final"));
}

TEST_F(CalibrateCliTest, BadDetectionsAreSkippedWithCountedWarningsNamingFileAndLine) {
  std::vector<std::string> lines = ReadLines(Log());
  // Splice the bad lines in after the first detection (declarations come first).
  size_t at = 0;
  for (size_t i = 0; i < lines.size() && at == 0; ++i) {
    if (lines[i].rfind("SL_DETECTION", 0) == 0) at = i + 1;
  }
  ASSERT_GT(at, 0u);
  const std::string stamp = " - 1.0 host 1.0";
  const std::vector<std::string> bad = {
      "SL_DETECTION cam99 0 100 200 140 200 140 160 100 160" + stamp,   // unknown camera
      "SL_DETECTION cam01 42 100 200 140 200 140 160 100 160" + stamp,  // unknown tag
      "SL_DETECTION cam01 0 100 200 5000 200 140 160 100 160" + stamp,  // outside the image
      "SL_DETECTION cam01 1 100 100 110 110 120 120 130 130" + stamp,   // collinear
      "SL_DETECTION cam01 0 100 200 140 200 nan 160 100 160" + stamp,   // malformed
  };
  lines.insert(lines.begin() + static_cast<long>(at), bad.begin(), bad.end());
  const std::string log = Dir() + "/bad.log";
  WriteLines(log, lines);
  auto line_of = [&](size_t k) { return log + ":" + std::to_string(at + 1 + k); };

  const std::string out = Dir() + "/bad_calib";
  const Result r = Sightline({"calibrate", "--log", log, "--out", out});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto report = ReadJson(out + "/report.json");
  const auto& w = report["warnings"];
  EXPECT_EQ(w["count"], 5) << w.dump(2);
  EXPECT_EQ(w["by_kind"]["unknown_camera"], 1);
  EXPECT_EQ(w["by_kind"]["unknown_tag"], 1);
  EXPECT_EQ(w["by_kind"]["corner_outside_image"], 1);
  EXPECT_EQ(w["by_kind"]["degenerate_corners"], 1);
  EXPECT_EQ(w["by_kind"]["malformed_line"], 1);
  std::map<std::string, std::string> where;
  for (const auto& item : w["list"]) where[item["kind"]] = item["where"];
  EXPECT_EQ(where["unknown_camera"], line_of(0));
  EXPECT_EQ(where["unknown_tag"], line_of(1));
  EXPECT_EQ(where["corner_outside_image"], line_of(2));
  EXPECT_EQ(where["degenerate_corners"], line_of(3));
  EXPECT_EQ(where["malformed_line"], line_of(4));
  // The rest of the log is still used: the same cameras as without the bad lines.
  const auto good = nlohmann::json::parse(
      Sightline({"calibrate", "--log", Log(), "--out", Dir() + "/good_calib"}).out);
  EXPECT_EQ(report["cameras_calibrated"], good["cameras_calibrated"]);
  EXPECT_EQ(report["errors_vs_truth"]["position_median_m"],
            ReadJson(Dir() + "/good_calib/report.json")["errors_vs_truth"]["position_median_m"]);
}

TEST_F(CalibrateCliTest, IntrinsicsComeFromTheWorldWhenTheLogHasNone) {
  std::vector<std::string> lines = ReadLines(Log());
  for (std::string& l : lines) {
    if (l.rfind("SL_CAMERA ", 0) != 0) continue;
    std::istringstream in(l);
    std::string type, id, w, h;
    in >> type >> id >> w >> h;
    l = type + " " + id + " " + w + " " + h;  // declared without intrinsics
  }
  const std::string log = Dir() + "/uncalibrated.log";
  WriteLines(log, lines);

  const Result without = Sightline({"calibrate", "--log", log, "--out", Dir() + "/no_world"});
  ASSERT_EQ(without.code, 0) << without.err;
  const auto report = ReadJson(Dir() + "/no_world/report.json");
  EXPECT_EQ(report["cameras_calibrated"], 0);
  EXPECT_EQ(report["warnings"]["by_kind"]["no_intrinsics"], 10);
  for (const auto& c : report["cameras"]) EXPECT_EQ(c["status"], "no_intrinsics");
  EXPECT_TRUE(io::ReadCamerasYaml(Dir() + "/no_world/cameras.yaml").empty());

  const Result with =
      Sightline({"calibrate", "--log", log, "--world", World(), "--out", Dir() + "/with_world"});
  ASSERT_EQ(with.code, 0) << with.err;
  const auto calibrated = ReadJson(Dir() + "/with_world/report.json");
  EXPECT_GE(calibrated["cameras_calibrated"].get<int>(), 2);
  EXPECT_EQ(calibrated["cameras"][0]["intrinsics_source"], "world");
}

// An uncalibrated network that recorded images: the same drive simulated
// with --images (every 2nd frame rendered) and --no-intrinsics. calibrate
// detects the target in the frames, calibrates each seen camera's
// intrinsics from them (the robot's motion makes the target a calibration
// object as large as the path) and then its pose. A missing and an
// unreadable frame are counted warnings naming the log line; the rest is used.
TEST_F(CalibrateCliTest, ImagesGiveTheIntrinsicsAndTheDetections) {
  const std::string log = Dir() + "/images.log";
  const Result s =
      Sightline({"simulate", "--world", World(), "--path", Dir() + "/path.txt", "--seed", "3",
                 "--no-laser", "--images", "--image-every", "2", "--tag-bitmaps",
                 testing::DataPath("apriltag/tags"), "--no-intrinsics", "--out", log});
  ASSERT_EQ(s.code, 0) << s.err;
  const auto simulated = nlohmann::json::parse(s.out);
  ASSERT_GT(simulated["images"].get<int>(), 20);
  std::vector<std::string> lines = ReadLines(log);
  for (const std::string& l : lines) {
    ASSERT_EQ(l.rfind("SL_DETECTION", 0), std::string::npos) << "images replace detections";
  }
  std::ofstream(Dir() + "/images.images/garbage.png") << "not a png";
  lines.push_back("SL_IMAGE cam01 images.images/missing.png 60.0 sightline 60.0");
  lines.push_back("SL_IMAGE cam01 images.images/garbage.png 60.1 sightline 60.1");
  WriteLines(log, lines);
  const std::string out = Dir() + "/calib_images";
  const Result r = Sightline(
      {"calibrate", "--log", log, "--out", out, "--trajectory", Dir() + "/images.truth.tum"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto report = ReadJson(out + "/report.json");
  EXPECT_EQ(report["images"]["unreadable"], 2);
  EXPECT_EQ(report["warnings"]["by_kind"]["unreadable_image"], 2);
  bool names_line = false;
  for (const auto& w : report["warnings"]["list"]) {
    names_line = names_line || w["where"] == log + ":" + std::to_string(lines.size());
  }
  EXPECT_TRUE(names_line) << report["warnings"].dump(1);
  std::map<std::string, CameraIntrinsics> truth;
  for (const io::CameraRecord& c : io::ReadCamerasYaml(Dir() + "/images.cameras_true.yaml")) {
    truth[c.camera.id] = c.camera.intrinsics;
  }
  int from_images = 0;
  for (const auto& c : report["cameras"]) {
    if (c["status"] != "calibrated") continue;
    SCOPED_TRACE(c["id"].get<std::string>());
    EXPECT_EQ(c["intrinsics_source"], "images");
    const auto& k = c["intrinsics_from_images"];
    const CameraIntrinsics& t = truth.at(c["id"].get<std::string>());
    EXPECT_NEAR(k["camera_matrix"][0].get<double>(), t.fx, 0.03 * t.fx);
    EXPECT_NEAR(k["camera_matrix"][1].get<double>(), t.fy, 0.03 * t.fy);
    EXPECT_LT(k["rms_px"].get<double>(), 1.0);
    // Metres in the map from the true trajectory and the estimated intrinsics.
    EXPECT_LT(c["truth"]["position_error_m"].get<double>(), 0.15);
    ++from_images;
  }
  EXPECT_GE(from_images, 2);
}

TEST_F(CalibrateCliTest, CommandLineErrors) {
  EXPECT_EQ(Sightline({"calibrate", "--out", Dir() + "/x"}).code, kExitUsage);
  EXPECT_EQ(Sightline({"calibrate", "--log", Dir() + "/missing.log", "--out", Dir() + "/x"}).code,
            kExitUsage);
  // A log that is not a run log at all is an input error naming the file.
  const std::string empty = testing::WriteScratchFile("empty.log", "# nothing\n");
  const Result bad = Sightline({"calibrate", "--log", empty, "--out", Dir() + "/x"});
  EXPECT_EQ(bad.code, kExitInputError);
  EXPECT_NE(bad.err.find("empty.log"), std::string::npos) << bad.err;
  // Three of --trajectory-alphas' four numbers: the next option is not read
  // as the fourth, and the message says how many came.
  const Result three =
      Sightline({"calibrate", "--log", Log(), "--trajectory", Dir() + "/run.truth.tum",
                 "--trajectory-alphas", "1e-5", "1e-7", "1e-4", "--out", Dir() + "/x"});
  EXPECT_EQ(three.code, kExitUsage);
  EXPECT_NE(three.err.find("--trajectory-alphas: At least 4 required but received 3"),
            std::string::npos)
      << three.err;
}

// --trajectory: the run's true trajectory (run.truth.tum, what `simulate`
// writes) stands in for the laser SLAM's trajectory.tum; with it as the
// motion input the seen cameras come out at centimetres instead of the
// decimetres of this world's wheel odometry. (Running `sightline slam` first
// would make this test much slower; tests/estimation/camnet checks the
// filter with a noisy trajectory.)
// The documented pipeline: `sightline slam` on the run's laser, then
// `calibrate --trajectory` on its trajectory.tum. The same drive with the
// laser on; the laser SLAM's trajectory must calibrate the seen cameras
// several times better than the wheel odometry does.
TEST_F(CalibrateCliTest, SlamTrajectoryFeedsTheCalibration) {
  const std::string log = Dir() + "/laser.log";
  const Result s = Sightline(
      {"simulate", "--world", World(), "--path", Dir() + "/path.txt", "--seed", "3", "--out", log});
  ASSERT_EQ(s.code, 0) << s.err;
  const Result slam = Sightline(
      {"slam", "--log", log, "--particles", "10", "--seed", "1", "--out", Dir() + "/slam"});
  ASSERT_EQ(slam.code, 0) << slam.err;
  const Result odometry = Sightline({"calibrate", "--log", log, "--out", Dir() + "/calib_odom"});
  ASSERT_EQ(odometry.code, 0) << odometry.err;
  const Result with_slam = Sightline({"calibrate", "--log", log, "--out", Dir() + "/calib_slam",
                                      "--trajectory", Dir() + "/slam/trajectory.tum"});
  ASSERT_EQ(with_slam.code, 0) << with_slam.err;
  const auto a = nlohmann::json::parse(odometry.out)["errors_vs_truth"];
  const auto b = nlohmann::json::parse(with_slam.out)["errors_vs_truth"];
  ASSERT_GE(b["cameras"].get<int>(), 2);
  EXPECT_EQ(b["cameras"], a["cameras"]);
  EXPECT_LT(b["position_median_m"].get<double>(), 0.15);
  EXPECT_LT(b["position_median_m"].get<double>(), 0.5 * a["position_median_m"].get<double>())
      << "odometry " << a.dump() << "\nslam " << b.dump();
}

TEST_F(CalibrateCliTest, UsesAGivenTrajectoryAsTheMotionInput) {
  const std::string out = Dir() + "/calib_trajectory";
  const Result r =
      Sightline({"calibrate", "--log", Log(), "--out", out, "--trajectory",
                 Dir() + "/run.truth.tum", "--trajectory-alphas", "1e-5", "1e-7", "1e-4", "1e-6"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto summary = nlohmann::json::parse(r.out);
  EXPECT_GE(summary["cameras_calibrated"].get<int>(), 2);
  EXPECT_EQ(summary["warnings"], 0) << r.out;
  const auto report = ReadJson(out + "/report.json");
  EXPECT_NE(report["noise"]["motion_source"].get<std::string>().find("trajectory"),
            std::string::npos);
  EXPECT_EQ(report["noise"]["odometry_source"], "--trajectory-alphas");
  for (const auto& c : report["cameras"]) {
    if (c["status"] != "calibrated") continue;
    EXPECT_LT(c["truth"]["position_error_m"].get<double>(), 0.1) << c.dump();
    EXPECT_LT(c["truth"]["rotation_error_deg"].get<double>(), 1.0) << c.dump();
  }
  // A trajectory that does not exist is a command-line error.
  EXPECT_EQ(
      Sightline({"calibrate", "--log", Log(), "--out", out, "--trajectory", Dir() + "/missing.tum"})
          .code,
      2);
}

}  // namespace
}  // namespace sightline::cli
