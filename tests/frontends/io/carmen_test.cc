#include "frontends/io/carmen.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "frontends/io/text_io.h"
#include "tests/support/test_support.h"

namespace sightline::io {
namespace {

using sightline::testing::DataPath;
using sightline::testing::Pose2Near;
using sightline::testing::Pose3Near;
using sightline::testing::ScratchDir;
using sightline::testing::ThrowsInputError;
using sightline::testing::WriteScratchFile;

constexpr double kRangeTolerance_m = 5e-4;  // ranges are written with 3 decimals

// ------------------------------------------------------------------ helpers

LaserScan MakeScan(double time_s, int beams, double fov_rad, double max_range_m, int seed) {
  LaserScan s;
  s.time_s = time_s;
  s.angle_min_rad = -0.5 * fov_rad;
  s.angle_increment_rad = fov_rad / (beams - 1);
  s.max_range_m = max_range_m;
  for (int i = 0; i < beams; ++i) {
    s.ranges_m.push_back(i % 7 == 3 ? max_range_m : 0.25 + std::fmod(0.1234567 * (i + seed), 7.5));
  }
  s.pose_odom_robot = Pose2(1.0 + 0.1 * seed, -2.0 / 3.0, 0.3 * seed - 3.0);
  s.pose_odom_laser = s.pose_odom_robot * Pose2(0.12, 0.0, 0.0);
  return s;
}

TargetDetection MakeDetection(double time_s, const std::string& camera, int tag,
                              const std::string& image) {
  TargetDetection d;
  d.time_s = time_s;
  d.camera_id = camera;
  d.tag_id = tag;
  for (int k = 0; k < 4; ++k) d.corners_px[k] = {100.25 + 10 * k + time_s, 200.0 / 3.0 - k};
  d.image_path = image;
  return d;
}

// Every message type, declarations with and without optional parts, awkward
// doubles (1/3, large UNIX times, negative angles).
RunLog MakeFullLog() {
  RunLog log;
  log.params = {{"robot_length", "0.5"}, {"sightline_world", "worlds/hospital.yaml"}};
  DeclaredCamera a;
  a.id = "cam_a";
  a.width = 640;
  a.height = 480;
  CameraIntrinsics k;
  k.width = 640;
  k.height = 480;
  k.fx = 525.0;
  k.fy = 524.5;
  k.cx = 319.5;
  k.cy = 239.5 + 1.0 / 3.0;
  k.distortion = {0.1, -0.25, 1e-4, -2e-4, 0.01};
  a.intrinsics = k;
  DeclaredCamera b;
  b.id = "cam-b.2";
  b.width = 1280;
  b.height = 720;
  log.cameras = {a, b};
  TargetModel target;
  target.family = "tag36h11";
  for (int id : {3, 7, 12}) {
    TargetTag tag;
    tag.id = id;
    tag.size_m = 0.16;
    tag.pose_robot_tag = MakePose3(Eigen::Vector3d(0.1 * id, -0.05, 0.9),
                                   Eigen::Quaterniond(RotationFromRpy(0.3, -M_PI / 2, 0.1 * id)));
    target.tags.push_back(tag);
  }
  log.target = target;
  log.true_camera_poses["cam_a"] = LookAt(Eigen::Vector3d(5, 2, 2.5), Eigen::Vector3d(0, 0, 1));

  const double t0 = 1700000000.123456;
  for (int i = 0; i < 6; ++i) {
    const double t = t0 + 0.2 * i;
    OdometryReading o;
    o.time_s = t;
    o.pose_odom_robot = Pose2(0.5 * i, 1.0 / 3.0, 3.1 - 1.3 * i);
    o.tv_mps = 0.4;
    o.rv_radps = -0.1 * i;
    o.accel_mps2 = 0.01;
    log.Add(o);
    LaserScan s = MakeScan(t + 0.01, 181, M_PI, 8.0, i);
    if (i % 2 == 1) {
      s.accuracy_m = 0.01;
      for (size_t j = 0; j < s.ranges_m.size(); ++j) s.remissions.push_back(0.5 + 0.001 * j);
    }
    log.Add(s);
    log.Add(MakeDetection(t + 0.02, i % 2 ? "cam_a" : "cam-b.2", i % 2 ? 3 : 12,
                          i % 3 ? "images/cam_a/" + std::to_string(i) + ".png" : ""));
    CameraImage img;
    img.time_s = t + 0.03;
    img.camera_id = "cam_a";
    img.image_path = "images/raw_" + std::to_string(i) + ".jpg";
    log.Add(img);
    TruePose tp;
    tp.time_s = t + 0.04;
    tp.pose_map_robot = Pose2(10 + 0.5 * i, -4, 0.7 * i - 3.14);
    tp.pose_odom_robot = o.pose_odom_robot;
    log.Add(tp);
  }
  return log;
}

// The pose holds exactly the values written in a file.
void ExpectPoseValues(double x, double y, double yaw, const Pose2& a, const std::string& what) {
  EXPECT_EQ(a.x, x) << what;
  EXPECT_EQ(a.y, y) << what;
  EXPECT_EQ(a.yaw, yaw) << what;
}

void ExpectPose2Exact(const Pose2& e, const Pose2& a, const std::string& what) {
  EXPECT_EQ(e.x, a.x) << what;
  EXPECT_EQ(e.y, a.y) << what;
  EXPECT_EQ(e.yaw, a.yaw) << what;
}

// RunLog equality up to the printed precision: doubles exact, ranges to the
// 3 written decimals, Pose3 rotations through a quaternion.
void ExpectLogsEqual(const RunLog& e, const RunLog& a) {
  EXPECT_EQ(e.params, a.params);
  ASSERT_EQ(e.cameras.size(), a.cameras.size());
  for (size_t i = 0; i < e.cameras.size(); ++i) {
    EXPECT_EQ(e.cameras[i].id, a.cameras[i].id);
    EXPECT_EQ(e.cameras[i].width, a.cameras[i].width);
    EXPECT_EQ(e.cameras[i].height, a.cameras[i].height);
    ASSERT_EQ(e.cameras[i].intrinsics.has_value(), a.cameras[i].intrinsics.has_value());
    if (e.cameras[i].intrinsics) {
      EXPECT_EQ(e.cameras[i].intrinsics->Params(), a.cameras[i].intrinsics->Params());
      EXPECT_EQ(e.cameras[i].intrinsics->width, a.cameras[i].intrinsics->width);
      EXPECT_EQ(e.cameras[i].intrinsics->height, a.cameras[i].intrinsics->height);
    }
  }
  ASSERT_EQ(e.target.has_value(), a.target.has_value());
  if (e.target) {
    EXPECT_EQ(e.target->family, a.target->family);
    ASSERT_EQ(e.target->tags.size(), a.target->tags.size());
    for (size_t i = 0; i < e.target->tags.size(); ++i) {
      EXPECT_EQ(e.target->tags[i].id, a.target->tags[i].id);
      EXPECT_EQ(e.target->tags[i].size_m, a.target->tags[i].size_m);
      EXPECT_TRUE(Pose3Near(e.target->tags[i].pose_robot_tag, a.target->tags[i].pose_robot_tag,
                            1e-12, 1e-12));
    }
  }
  ASSERT_EQ(e.true_camera_poses.size(), a.true_camera_poses.size());
  for (const auto& [id, pose] : e.true_camera_poses) {
    ASSERT_EQ(a.true_camera_poses.count(id), 1u) << id;
    EXPECT_TRUE(Pose3Near(pose, a.true_camera_poses.at(id), 1e-12, 1e-12)) << id;
  }

  ASSERT_EQ(e.order.size(), a.order.size());
  for (size_t i = 0; i < e.order.size(); ++i) {
    EXPECT_EQ(e.order[i].type, a.order[i].type) << i;
    EXPECT_EQ(e.order[i].index, a.order[i].index) << i;
  }
  ASSERT_EQ(e.odometry.size(), a.odometry.size());
  for (size_t i = 0; i < e.odometry.size(); ++i) {
    const OdometryReading &x = e.odometry[i], &y = a.odometry[i];
    EXPECT_EQ(x.time_s, y.time_s);
    ExpectPose2Exact(x.pose_odom_robot, y.pose_odom_robot, "odometry " + std::to_string(i));
    EXPECT_EQ(x.tv_mps, y.tv_mps);
    EXPECT_EQ(x.rv_radps, y.rv_radps);
    EXPECT_EQ(x.accel_mps2, y.accel_mps2);
  }
  ASSERT_EQ(e.scans.size(), a.scans.size());
  for (size_t i = 0; i < e.scans.size(); ++i) {
    const LaserScan &x = e.scans[i], &y = a.scans[i];
    const std::string what = "scan " + std::to_string(i);
    EXPECT_EQ(x.time_s, y.time_s) << what;
    EXPECT_NEAR(x.angle_min_rad, y.angle_min_rad, 1e-12) << what;
    EXPECT_NEAR(x.angle_increment_rad, y.angle_increment_rad, 1e-12) << what;
    EXPECT_EQ(x.max_range_m, y.max_range_m) << what;
    EXPECT_EQ(x.accuracy_m, y.accuracy_m) << what;
    ASSERT_EQ(x.ranges_m.size(), y.ranges_m.size()) << what;
    for (size_t j = 0; j < x.ranges_m.size(); ++j) {
      EXPECT_NEAR(x.ranges_m[j], y.ranges_m[j], kRangeTolerance_m) << what << " beam " << j;
      EXPECT_EQ(x.IsMaxRange(j), y.IsMaxRange(j)) << what << " beam " << j;
    }
    EXPECT_EQ(x.remissions, y.remissions) << what;
    ExpectPose2Exact(x.pose_odom_robot, y.pose_odom_robot, what);
    ExpectPose2Exact(x.pose_odom_laser, y.pose_odom_laser, what);
  }
  ASSERT_EQ(e.detections.size(), a.detections.size());
  for (size_t i = 0; i < e.detections.size(); ++i) {
    const TargetDetection &x = e.detections[i], &y = a.detections[i];
    EXPECT_EQ(x.time_s, y.time_s);
    EXPECT_EQ(x.camera_id, y.camera_id);
    EXPECT_EQ(x.tag_id, y.tag_id);
    for (int k = 0; k < 4; ++k) EXPECT_EQ(x.corners_px[k], y.corners_px[k]);
    EXPECT_EQ(x.image_path, y.image_path);
  }
  ASSERT_EQ(e.images.size(), a.images.size());
  for (size_t i = 0; i < e.images.size(); ++i) {
    EXPECT_EQ(e.images[i].time_s, a.images[i].time_s);
    EXPECT_EQ(e.images[i].camera_id, a.images[i].camera_id);
    EXPECT_EQ(e.images[i].image_path, a.images[i].image_path);
  }
  ASSERT_EQ(e.true_poses.size(), a.true_poses.size());
  for (size_t i = 0; i < e.true_poses.size(); ++i) {
    EXPECT_EQ(e.true_poses[i].time_s, a.true_poses[i].time_s);
    ExpectPose2Exact(e.true_poses[i].pose_map_robot, a.true_poses[i].pose_map_robot, "true");
    ExpectPose2Exact(e.true_poses[i].pose_odom_robot, a.true_poses[i].pose_odom_robot, "true");
  }
}

std::vector<std::string> Lines(const std::string& path) {
  std::vector<std::string> lines;
  std::istringstream in(ReadTextFile(path));
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  return lines;
}

// An ODOM line with the given pose and time.
std::string Odom(double time_s) {
  return "ODOM 1 2 0.5 0 0 0 " + FormatDouble(time_s) + " host " + FormatDouble(time_s) + "\n";
}

// A FLASER line with 'n' beams of 1.5 m.
std::string Flaser(int n, double time_s) {
  std::string line = "FLASER " + std::to_string(n);
  for (int i = 0; i < n; ++i) line += " 1.5";
  return line + " 1 2 0.5 1 2 0.5 " + FormatDouble(time_s) + " host 0.1\n";
}

// ------------------------------------------------------------ round trips

TEST(CarmenTest, RoundTripRobotLaser1) {
  const RunLog log = MakeFullLog();
  const std::string path = ScratchDir() + "/run.clf";
  WriteCarmenLog(log, path);
  CarmenReadReport report;
  const RunLog back = ReadCarmenLog(path, {}, &report);
  ExpectLogsEqual(log, back);
  EXPECT_TRUE(report.errors.empty());
  EXPECT_TRUE(report.skipped_types.empty());
}

TEST(CarmenTest, RoundTripGzip) {
  const RunLog log = MakeFullLog();
  const std::string path = ScratchDir() + "/run.clf.gz";
  WriteCarmenLog(log, path);
  std::ifstream raw(path, std::ios::binary);
  EXPECT_EQ(raw.get(), 0x1f);  // really gzip
  ExpectLogsEqual(log, ReadCarmenLog(path));
}

TEST(CarmenTest, RoundTripFlaserWithFovAndMaxRangeParams) {
  RunLog log;
  log.params = {{"robot_front_laser_fov", "270"}, {"robot_front_laser_max", "8"}};
  for (int i = 0; i < 5; ++i) {
    OdometryReading o;
    o.time_s = 100.0 + i;
    o.pose_odom_robot = Pose2(i, 0, 0.1 * i);
    log.Add(o);
    log.Add(MakeScan(100.5 + i, 541, 270.0 * M_PI / 180.0, 8.0, i));
  }
  const std::string path = ScratchDir() + "/flaser.clf";
  CarmenWriteOptions options;
  options.laser_format = CarmenWriteOptions::LaserFormat::kFlaser;
  options.hostname = "robot7";
  WriteCarmenLog(log, path, options);
  const RunLog back = ReadCarmenLog(path);
  ExpectLogsEqual(log, back);
  for (const std::string& line : Lines(path)) {
    EXPECT_EQ(line.rfind("ROBOTLASER1", 0), std::string::npos);
  }
}

TEST(CarmenTest, WritesCarmenLoggerLayout) {
  RunLog log;
  log.params = {{"robot_length", "0.5"}};
  OdometryReading o;
  o.time_s = 1134864629.895182;
  o.pose_odom_robot = Pose2(576.536523, 0.106594, -2.255213);
  o.tv_mps = 0.25;
  log.Add(o);
  LaserScan s = MakeScan(1134864630.5, 3, M_PI, 81.0, 0);
  s.ranges_m = {1.4, 81.91, 0.12345};
  log.Add(s);
  const std::string path = ScratchDir() + "/layout.clf";
  CarmenWriteOptions options;
  options.laser_format = CarmenWriteOptions::LaserFormat::kFlaser;
  WriteCarmenLog(log, path, options);
  const std::vector<std::string> lines = Lines(path);
  ASSERT_GE(lines.size(), 4u);
  EXPECT_EQ(lines[0], "# CARMEN Logfile");
  EXPECT_EQ(lines[1].rfind("# Sightline run log", 0), 0u) << lines[1];
  const auto find = [&](const std::string& prefix) {
    for (const std::string& l : lines)
      if (l.rfind(prefix, 0) == 0) return l;
    return std::string();
  };
  EXPECT_EQ(find("PARAM"), "PARAM robot_length 0.5 0 sightline 0");
  // Both timestamps of a message equal its time, printed exactly.
  EXPECT_EQ(find("ODOM"),
            "ODOM 576.536523 0.106594 -2.255213 0.25 0 0 1134864629.895182 sightline "
            "1134864629.895182");
  const std::string flaser = find("FLASER");
  EXPECT_EQ(flaser.rfind("FLASER 3 1.400 81.910 0.123 ", 0), 0u) << flaser;
  EXPECT_NE(flaser.find(" 1134864630.5 sightline 1134864630.5"), std::string::npos) << flaser;
}

TEST(CarmenTest, DeclarationsComeBeforeMessages) {
  const std::string path = ScratchDir() + "/order.clf";
  WriteCarmenLog(MakeFullLog(), path);
  const std::vector<std::string> lines = Lines(path);
  size_t last_declaration = 0, first_message = lines.size();
  for (size_t i = 0; i < lines.size(); ++i) {
    const std::string type = lines[i].substr(0, lines[i].find(' '));
    if (type == "PARAM" || type == "SL_CAMERA" || type == "SL_TARGET" || type == "SL_TARGET_TAG" ||
        type == "SL_TRUE_CAMERA") {
      last_declaration = i;
    } else if (type != "#") {
      first_message = std::min(first_message, i);
    }
  }
  EXPECT_LT(last_declaration, first_message);
}

// ------------------------------------------------------------ reading details

TEST(CarmenTest, FlaserGeometryDefaultsTo180DegAnd81m) {
  const std::string path = WriteScratchFile("default.clf", Flaser(181, 5.0));
  const RunLog log = ReadCarmenLog(path);
  ASSERT_EQ(log.scans.size(), 1u);
  const LaserScan& s = log.scans[0];
  EXPECT_DOUBLE_EQ(s.angle_min_rad, -M_PI / 2);
  EXPECT_DOUBLE_EQ(s.angle_increment_rad, M_PI / 180);
  EXPECT_DOUBLE_EQ(s.fov_rad(), M_PI);
  EXPECT_EQ(s.max_range_m, 81.0);
  EXPECT_EQ(s.accuracy_m, 0.0);
  EXPECT_TRUE(s.remissions.empty());
  EXPECT_EQ(s.time_s, 5.0);
}

TEST(CarmenTest, FlaserGeometryFromLaserParamsAnywhereInFile) {
  // laser_front_laser_fov applies even when the PARAM line follows the scan.
  const std::string path =
      WriteScratchFile("params.clf", Flaser(101, 5.0) +
                                         "PARAM laser_front_laser_fov 100 1 host 1\n"
                                         "PARAM laser_front_laser_max 30.5\n");
  const LaserScan s = ReadCarmenLog(path).scans.at(0);
  EXPECT_DOUBLE_EQ(s.angle_min_rad, -50.0 * M_PI / 180);
  EXPECT_DOUBLE_EQ(s.angle_increment_rad, M_PI / 180);
  EXPECT_EQ(s.max_range_m, 30.5);
  // robot_front_laser_* take precedence over laser_front_laser_*.
  const std::string both = WriteScratchFile(
      "both.clf",
      "PARAM laser_front_laser_fov 100\nPARAM robot_front_laser_fov 200\n" + Flaser(101, 5.0));
  EXPECT_DOUBLE_EQ(ReadCarmenLog(both).scans.at(0).angle_increment_rad, 2.0 * M_PI / 180);
}

TEST(CarmenTest, SkipsCommentsAndCountsUnknownTypes) {
  const std::string path =
      WriteScratchFile("mixed.clf",
                       "# CARMEN Logfile\n"
                       "# file format is one message per line\n"
                       "\n"
                       "SYNC 1 host 1\n" +
                           Odom(1.0) + "NMEAGGA 1 2 3 4 host 5\nSYNC 2 host 2\n" + Flaser(3, 2.0) +
                           "TRUEPOS 1 2 3 4 5 6 3.5 host 0\n");
  CarmenReadReport report;
  const RunLog log = ReadCarmenLog(path, {}, &report);
  EXPECT_EQ(report.lines, 9);
  EXPECT_EQ(report.skipped_types.size(), 2u);
  EXPECT_EQ(report.skipped_types["SYNC"], 2);
  EXPECT_EQ(report.skipped_types["NMEAGGA"], 1);
  EXPECT_TRUE(report.errors.empty());
  ASSERT_EQ(log.order.size(), 3u);
  EXPECT_EQ(log.order[0].type, RunLog::MessageType::kOdometry);
  EXPECT_EQ(log.order[1].type, RunLog::MessageType::kLaser);
  EXPECT_EQ(log.order[2].type, RunLog::MessageType::kTruePose);
  EXPECT_EQ(log.true_poses[0].time_s, 3.5);
  // TRUEPOS yaw 3 and 6 rad: kept as angles in [-pi, pi).
  EXPECT_TRUE(Pose2Near(Pose2(1, 2, 3), log.true_poses[0].pose_map_robot, 0, 1e-15));
  EXPECT_TRUE(Pose2Near(Pose2(4, 5, 6), log.true_poses[0].pose_odom_robot, 0, 1e-15));
  EXPECT_LT(log.true_poses[0].pose_odom_robot.yaw, M_PI);
}

TEST(CarmenTest, ReadsRobotLaser1Fields) {
  const std::string path =
      WriteScratchFile("rl.clf",
                       "ROBOTLASER1 0 -1.5708 3.1416 0.0175 50.0 0.01 1 3 1.0 60.0 2.0 3 10 20 30 "
                       "1.0 2.0 0.3 1.1 2.1 0.31 0.5 0.1 0.2 0.3 1000000 13.0 host 13.1\n");
  const LaserScan s = ReadCarmenLog(path).scans.at(0);
  EXPECT_EQ(s.angle_min_rad, -1.5708);
  EXPECT_EQ(s.angle_increment_rad, 0.0175);
  EXPECT_EQ(s.max_range_m, 50.0);
  EXPECT_EQ(s.accuracy_m, 0.01);
  EXPECT_EQ(s.ranges_m, (std::vector<double>{1.0, 60.0, 2.0}));
  EXPECT_TRUE(s.IsMaxRange(1));
  EXPECT_EQ(s.remissions, (std::vector<double>{10, 20, 30}));
  ExpectPoseValues(1.0, 2.0, 0.3, s.pose_odom_laser, "laser");
  ExpectPoseValues(1.1, 2.1, 0.31, s.pose_odom_robot, "robot");
  EXPECT_EQ(s.time_s, 13.0);
}

// ------------------------------------------------------------ malformed input

// Declarations the SL_* cases refer to.
const char kDeclarations[] =
    "SL_CAMERA cam0 640 480\n"
    "SL_TARGET tag36h11 2\n"
    "SL_TARGET_TAG 1 0.16 0 0 1 0 0 0 1\n"
    "SL_TARGET_TAG 2 0.16 0 0 1 0 0 0 1\n";

struct BadLog {
  const char* name;
  std::string content;
  std::vector<std::string> fragments;  // besides the file name
};

// Readable test names in ctest ("... # GetParam() = empty").
void PrintTo(const BadLog& bad, std::ostream* os) { *os << bad.name; }

class CarmenMalformedTest : public ::testing::TestWithParam<BadLog> {};

TEST_P(CarmenMalformedTest, ThrowsNamingFileLineRecordAndProblem) {
  const BadLog& bad = GetParam();
  const std::string path = WriteScratchFile(std::string(bad.name) + ".clf", bad.content);
  std::vector<std::string> fragments = bad.fragments;
  fragments.push_back(path);
  EXPECT_TRUE(ThrowsInputError([&] { ReadCarmenLog(path); }, fragments));
}

const std::string kOdom = Odom(1.0);
const std::string kDetection = "SL_DETECTION cam0 1 1 2 3 4 5 6 7 8 - 2.0 host 2.0\n";

INSTANTIATE_TEST_SUITE_P(
    Cases, CarmenMalformedTest,
    ::testing::Values(
        // Truncation and field counts.
        BadLog{"truncated_last_line",
               kOdom + kOdom + "FLASER 3 1.5 1.5 1.5 1 2",
               {":3: FLASER:", "declares 3 beams, so expects 14 fields, found 7", "truncated line",
                "without a newline"}},
        BadLog{"odom_too_few",
               kOdom + "ODOM 1 2 0.5 0 0 0 1.0 host\n",
               {":2: ODOM:", "line ends after 9 fields", "(logger timestamp)", "truncated"}},
        BadLog{"odom_too_many",
               "ODOM 1 2 0.5 0 0 0 1.0 host 1.0 extra\n",
               {":1: ODOM:", "expected 10 fields, found 11", "'extra'"}},
        BadLog{"flaser_beam_count_low",
               Flaser(3, 1.0).replace(7, 1, "4"),
               {":1: FLASER:", "declares 4 beams, so expects 15 fields, found 14",
                "beam count that does not match the ranges"}},
        BadLog{"flaser_beam_count_high",
               Flaser(3, 1.0).replace(7, 1, "2"),
               {":1: FLASER:", "declares 2 beams but the line holds 3 ranges"}},
        BadLog{"flaser_no_count", "FLASER\n", {":1: FLASER:", "(beam count)", "truncated"}},
        BadLog{"flaser_zero_beams",
               "FLASER 0 1 2 0.5 1 2 0.5 1 host 1\n",
               {":1: FLASER:", "(beam count): 0 is outside [1,"}},
        BadLog{"flaser_count_not_integer",
               Flaser(3, 1.0).replace(7, 1, "3.0"),
               {":1: FLASER:", "'3.0' is not an integer"}},
        BadLog{"robotlaser_truncated",
               "ROBOTLASER1 0 -1.5 3.1 0.01 50 0.01 0 300 1 2 3\n",
               {":1: ROBOTLASER1:", "declares 300 beams", "truncated line or wrong beam count"}},
        BadLog{"robotlaser_remission_count",
               "ROBOTLASER1 0 -1.5 3.1 0.01 50 0.01 0 2 1 2 1 9 1 2 0.3 1 2 0.3 0 0 0 0 0 1 h 1\n",
               {":1: ROBOTLASER1:", "remission count 1 must be 0 or the beam count 2"}},
        BadLog{"robotlaser_extra_field",
               "ROBOTLASER1 0 -1.5 3.1 0.01 50 0.01 0 2 1 2 0 1 2 0.3 1 2 0.3 0 0 0 0 0 1 h 1 x\n",
               {":1: ROBOTLASER1:", "declares 2 beams and 0 remissions", "found 27"}},
        BadLog{"param_field_count",
               "PARAM robot_length 0.5 1\n" + kOdom,
               {":1: PARAM:", "expected 3 or 6 fields", "found 4"}},
        BadLog{"truepos_short", "TRUEPOS 1 2 3 4 5 6 7\n", {":1: TRUEPOS:", "truncated"}},
        // Numbers.
        BadLog{"odom_nan",
               kOdom + "ODOM 1 nan 0.5 0 0 0 1.0 host 1.0\n",
               {":2: ODOM:", "field 3 (odometry y): 'nan' is not a finite number"}},
        BadLog{"timestamp_inf",
               "ODOM 1 2 0.5 0 0 0 inf host 1.0\n",
               {":1: ODOM:", "(timestamp)", "not a finite number"}},
        BadLog{"range_inf",
               "FLASER 3 1.5 inf 1.5 1 2 0.5 1 2 0.5 1.0 host 1.0\n",
               {":1: FLASER:", "field 4 (range 2): 'inf' is not a finite number"}},
        BadLog{"range_bad_number",
               "# h\nFLASER 3 1.5 1.5 1.5x 1 2 0.5 1 2 0.5 1.0 host 1.0\n",
               {":2: FLASER:", "field 5 (range 3): '1.5x' is not a number"}},
        BadLog{"range_negative",
               "FLASER 3 1.5 -0.2 1.5 1 2 0.5 1 2 0.5 1.0 host 1.0\n",
               {":1: FLASER:", "field 4 (range 2): '-0.2' is negative"}},
        BadLog{"max_range_zero",
               "ROBOTLASER1 0 -1.5 3.1 0.01 0 0.01 0 2 1 2 0 1 2 0.3 1 2 0.3 0 0 0 0 0 1 h 1\n",
               {":1: ROBOTLASER1:", "(max range)", "must be > 0"}},
        BadLog{"param_bad_fov",
               "PARAM robot_front_laser_fov abc\n" + kOdom,
               {":1: PARAM:", "robot_front_laser_fov 'abc' is not a field of view"}},
        BadLog{"param_negative_max",
               "PARAM laser_front_laser_max -3\n" + kOdom,
               {":1: PARAM:", "laser_front_laser_max '-3' is not a range"}},
        BadLog{"not_a_type", kOdom + "1.40 1.39 1.38\n", {":2:", "'1.40' is not a message type"}},
        // Sightline declarations.
        BadLog{"detection_undeclared_camera",
               std::string(kDeclarations) + kOdom + "SL_DETECTION cam9 1 1 2 3 4 5 6 7 8 - 2 h 2\n",
               {":6: SL_DETECTION:", "camera 'cam9' is not declared by an earlier SL_CAMERA"}},
        BadLog{"detection_before_camera",
               kDetection + "SL_CAMERA cam0 640 480\n",
               {":1: SL_DETECTION:", "'cam0' is not declared"}},
        BadLog{
            "detection_undeclared_tag",
            std::string(kDeclarations) + "SL_DETECTION cam0 5 1 2 3 4 5 6 7 8 - 2 h 2\n",
            {":5: SL_DETECTION:", "tag 5 is not declared by the SL_TARGET_TAG lines", "(line 2)"}},
        BadLog{"detection_short",
               std::string(kDeclarations) + "SL_DETECTION cam0 1 1 2 3 4 5 6 7 8 - 2 h\n",
               {":5: SL_DETECTION:", "(logger timestamp)", "truncated"}},
        BadLog{"detection_nan_corner",
               std::string(kDeclarations) + "SL_DETECTION cam0 1 1 2 nan 4 5 6 7 8 - 2 h 2\n",
               {":5: SL_DETECTION:", "(u1): 'nan' is not a finite number"}},
        BadLog{"image_without_file",
               std::string(kDeclarations) + "SL_IMAGE cam0 - 2 h 2\n",
               {":5: SL_IMAGE:", "needs an image file"}},
        BadLog{"camera_twice",
               "SL_CAMERA c 640 480\nSL_CAMERA c 640 480\n" + kOdom,
               {":2: SL_CAMERA:", "camera 'c' is declared twice"}},
        BadLog{"camera_field_count",
               "SL_CAMERA c 640 480 500 500 320\n" + kOdom,
               {":1: SL_CAMERA:", "expected 4 or 13 fields", "found 7"}},
        BadLog{"camera_zero_width",
               "SL_CAMERA c 0 480\n" + kOdom,
               {":1: SL_CAMERA:", "(width): 0 is outside"}},
        BadLog{"camera_negative_fx",
               "SL_CAMERA c 640 480 -500 500 320 240 0 0 0 0 0\n" + kOdom,
               {":1: SL_CAMERA:", "(fx)", "must be > 0"}},
        BadLog{"tag_without_target",
               "SL_TARGET_TAG 1 0.16 0 0 1 0 0 0 1\n" + kOdom,
               {":1: SL_TARGET_TAG:", "no SL_TARGET line"}},
        BadLog{"too_many_tags",
               std::string(kDeclarations) + "SL_TARGET_TAG 3 0.16 0 0 1 0 0 0 1\n" + kOdom,
               {":5: SL_TARGET_TAG:", "declares 2 tags"}},
        BadLog{"too_few_tags",
               "SL_TARGET tag36h11 3\nSL_TARGET_TAG 1 0.16 0 0 1 0 0 0 1\n" + kOdom,
               {":1: SL_TARGET:", "declares 3 tags but 1 SL_TARGET_TAG lines follow"}},
        BadLog{"tag_twice",
               "SL_TARGET t 2\nSL_TARGET_TAG 1 0.16 0 0 1 0 0 0 1\n"
               "SL_TARGET_TAG 1 0.16 0 0 1 0 0 0 1\n" +
                   kOdom,
               {":3: SL_TARGET_TAG:", "tag 1 is declared twice"}},
        BadLog{"tag_non_unit_quaternion",
               "SL_TARGET t 1\nSL_TARGET_TAG 1 0.16 0 0 1 0 0 0 1.1\n" + kOdom,
               {":2: SL_TARGET_TAG:", "has norm 1.1, not 1"}},
        BadLog{"target_after_detection",
               std::string("SL_CAMERA cam0 640 480\n") + kDetection + "SL_TARGET t 1\n",
               {":3: SL_TARGET:", "after the first SL_DETECTION (line 2)"}},
        BadLog{"second_target",
               std::string(kDeclarations) + "SL_TARGET t 1\n",
               {":5: SL_TARGET:", "a second target", "line 2"}},
        BadLog{"true_camera_undeclared",
               "SL_TRUE_CAMERA cam0 0 0 0 0 0 0 1\n" + kOdom,
               {":1: SL_TRUE_CAMERA:", "'cam0' is not declared"}},
        // Files without messages.
        BadLog{"empty", "", {"empty file"}},
        BadLog{"only_comments", "# CARMEN Logfile\n\n# nothing\n", {"empty file"}},
        BadLog{"only_params",
               "PARAM robot_length 0.5\nSL_CAMERA c 1 1\n",
               {"no CARMEN messages", "in 2 lines"}},
        BadLog{"only_unknown",
               "RAWLASER1 1 2 3\nSYNC x\n",
               {"no CARMEN messages", "RAWLASER1 (1)", "SYNC (1)"}},
        BadLog{"binary", std::string("ODOM \0\1\2\n", 9) + kOdom, {":1:", "NUL byte"}}),
    [](const ::testing::TestParamInfo<BadLog>& p) { return std::string(p.param.name); });

TEST(CarmenTest, MissingFileThrows) {
  EXPECT_TRUE(ThrowsInputError([] { ReadCarmenLog(ScratchDir() + "/none.clf"); },
                               {"none.clf", "cannot open"}));
}

TEST(CarmenTest, SkipModeRecordsMalformedLinesAndKeepsTheRest) {
  const std::string path = WriteScratchFile(
      "skip.clf", std::string(kDeclarations) + Odom(1.0) +                     // lines 1-5
                      "ODOM 1 nan 0.5 0 0 0 1.5 host 1.5\n" +                  // line 6: bad
                      Flaser(3, 2.0) +                                         // line 7
                      "FLASER 4 1 1 1 1 2 0.5 1 2 0.5 2 h 2\n" +               // line 8: bad count
                      "SL_DETECTION cam0 9 1 2 3 4 5 6 7 8 - 3 h 3\n" +        // line 9: bad tag
                      "SL_DETECTION cam0 2 1 2 3 4 5 6 7 8 img.png 3 h 3\n" +  // line 10
                      "SYNC\n");
  CarmenReadOptions options;
  options.skip_malformed_lines = true;
  CarmenReadReport report;
  const RunLog log = ReadCarmenLog(path, options, &report);
  EXPECT_EQ(report.lines, 11);
  ASSERT_EQ(report.errors.size(), 3u);
  EXPECT_EQ(report.errors[0].rfind(path + ":6: ODOM:", 0), 0u) << report.errors[0];
  EXPECT_EQ(report.errors[1].rfind(path + ":8: FLASER:", 0), 0u) << report.errors[1];
  EXPECT_EQ(report.errors[2].rfind(path + ":9: SL_DETECTION:", 0), 0u) << report.errors[2];
  EXPECT_EQ(report.skipped_types.at("SYNC"), 1);
  EXPECT_EQ(log.odometry.size(), 1u);
  EXPECT_EQ(log.scans.size(), 1u);
  ASSERT_EQ(log.detections.size(), 1u);
  EXPECT_EQ(log.detections[0].tag_id, 2);
  EXPECT_EQ(log.detections[0].image_path, "img.png");
  EXPECT_EQ(log.order.size(), 3u);

  // Without skipping, the first bad line throws.
  EXPECT_TRUE(ThrowsInputError([&] { ReadCarmenLog(path); }, {path + ":6: ODOM:"}));
  // More than max_errors malformed lines: give up at the one too many.
  options.max_errors = 2;
  EXPECT_TRUE(ThrowsInputError([&] { ReadCarmenLog(path, options); },
                               {path + ":9: SL_DETECTION:", "more than 2 malformed lines"}));
}

TEST(CarmenTest, DetectionTagsAreFreeWithoutTarget) {
  const std::string path = WriteScratchFile(
      "notarget.clf", "SL_CAMERA cam0 640 480\nSL_DETECTION cam0 99 1 2 3 4 5 6 7 8 - 3 h 3\n");
  const RunLog log = ReadCarmenLog(path);
  EXPECT_FALSE(log.target.has_value());
  ASSERT_EQ(log.detections.size(), 1u);
  EXPECT_EQ(log.detections[0].tag_id, 99);
  EXPECT_TRUE(log.detections[0].image_path.empty());
}

// ------------------------------------------------------------ writer checks

TEST(CarmenTest, FlaserWriterRefusesScansItCannotReproduce) {
  RunLog log;
  log.Add(MakeScan(1.0, 181, M_PI, 8.0, 0));  // 8 m max range, but no PARAM says so
  const std::string path = ScratchDir() + "/refused.clf";
  CarmenWriteOptions options;
  options.laser_format = CarmenWriteOptions::LaserFormat::kFlaser;
  EXPECT_TRUE(ThrowsInputError([&] { WriteCarmenLog(log, path, options); },
                               {path, "scan 0", "FLASER implies", "max range 81"}));
  log.params = {{"robot_front_laser_max", "8"}};
  log.scans[0].remissions.assign(181, 1.0);
  EXPECT_TRUE(ThrowsInputError([&] { WriteCarmenLog(log, path, options); },
                               {path, "scan 0", "no accuracy or remission"}));
  EXPECT_FALSE(std::filesystem::exists(path));
  log.scans[0].remissions.clear();
  WriteCarmenLog(log, path, options);
  EXPECT_TRUE(std::filesystem::exists(path));
}

TEST(CarmenTest, WriterRefusesLogsItCannotReadBack) {
  const std::string path = ScratchDir() + "/bad.clf";
  const auto expect_refused = [&](const RunLog& log, const std::vector<std::string>& fragments) {
    std::vector<std::string> all = fragments;
    all.push_back(path);
    EXPECT_TRUE(ThrowsInputError([&] { WriteCarmenLog(log, path); }, all));
    EXPECT_FALSE(std::filesystem::exists(path));
    EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  };
  {
    RunLog log = MakeFullLog();
    log.detections[1].camera_id = "nowhere";
    expect_refused(log, {"detection 1", "camera 'nowhere' is not declared"});
  }
  {
    RunLog log = MakeFullLog();
    log.detections[0].tag_id = 4;
    expect_refused(log, {"detection 0", "tag 4"});
  }
  {
    RunLog log = MakeFullLog();
    log.odometry[2].pose_odom_robot.x = NAN;
    expect_refused(log, {"odometry 2", "not finite"});
  }
  {
    RunLog log = MakeFullLog();
    log.scans[1].ranges_m[5] = -1.0;
    expect_refused(log, {"scan 1 range", "negative"});
  }
  {
    RunLog log = MakeFullLog();
    log.images[0].image_path = "my image.png";
    expect_refused(log, {"image 0 image path 'my image.png'", "whitespace"});
  }
  {
    RunLog log = MakeFullLog();
    log.params.push_back({"robot_front_laser_fov", "wide"});
    expect_refused(log, {"PARAM robot_front_laser_fov 'wide'"});
  }
  {
    RunLog log = MakeFullLog();
    log.scans.push_back(log.scans[0]);  // not in 'order'
    expect_refused(log, {"RunLog::order", "use RunLog::Add"});
  }
  {
    RunLog log = MakeFullLog();
    log.true_camera_poses["ghost"] = Pose3::Identity();
    expect_refused(log, {"undeclared camera 'ghost'"});
  }
}

TEST(CarmenTest, FailedWriteKeepsThePreviousFile) {
  const std::string path = ScratchDir() + "/keep.clf";
  WriteCarmenLog(MakeFullLog(), path);
  const std::string before = ReadTextFile(path);
  RunLog bad = MakeFullLog();
  bad.true_poses.back().time_s = INFINITY;  // the last message: fails late
  EXPECT_THROW(WriteCarmenLog(bad, path), InputError);
  EXPECT_EQ(ReadTextFile(path), before);
}

// ------------------------------------------------------------ the real MIT CSAIL log

// data/slam/mit-csail.clf.gz (see data/slam/SOURCES.md): 1988 FLASER scans
// recorded by C. Stachniss, read once for the tests below.
class MitCsailLogTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    path_ = new std::string(DataPath("slam/mit-csail.clf.gz"));
    ASSERT_TRUE(std::filesystem::exists(*path_)) << *path_ << " is missing";
    report_ = new CarmenReadReport;
    log_ = new RunLog(ReadCarmenLog(*path_, {}, report_));
  }
  static void TearDownTestSuite() {
    delete log_;
    delete report_;
    delete path_;
  }
  void SetUp() override { ASSERT_NE(log_, nullptr); }
  static std::string* path_;
  static RunLog* log_;
  static CarmenReadReport* report_;
};
std::string* MitCsailLogTest::path_ = nullptr;
RunLog* MitCsailLogTest::log_ = nullptr;
CarmenReadReport* MitCsailLogTest::report_ = nullptr;

TEST_F(MitCsailLogTest, ReadsAll1988ScansOf361Beams) {
  EXPECT_EQ(report_->lines, 1988);
  EXPECT_TRUE(report_->errors.empty());
  EXPECT_TRUE(report_->skipped_types.empty());
  ASSERT_EQ(log_->scans.size(), 1988u);
  EXPECT_TRUE(log_->odometry.empty());
  EXPECT_EQ(log_->order.size(), 1988u);
  for (const LaserScan& s : log_->scans) {
    ASSERT_EQ(s.ranges_m.size(), 361u);
    // No PARAM lines: 180 deg in 0.5 deg steps, 81 m max range.
    EXPECT_DOUBLE_EQ(s.angle_min_rad, -M_PI / 2);
    EXPECT_DOUBLE_EQ(s.angle_increment_rad, 0.5 * M_PI / 180);
    EXPECT_EQ(s.max_range_m, 81.0);
  }
}

TEST_F(MitCsailLogTest, TimestampsSpanTheLogAndIncrease) {
  ASSERT_EQ(log_->scans.size(), 1988u);
  EXPECT_EQ(log_->scans.front().time_s, 1134864629.895182);
  EXPECT_EQ(log_->scans.back().time_s, 1134865053.892206);
  for (size_t i = 1; i < log_->scans.size(); ++i) {
    ASSERT_GT(log_->scans[i].time_s, log_->scans[i - 1].time_s) << "scan " << i;
  }
}

TEST_F(MitCsailLogTest, FirstAndLastScanAsInTheFile) {
  ASSERT_EQ(log_->scans.size(), 1988u);
  // "... 576.536523 0.106594 -2.255213 576.536523 0.106594 -2.255213 1134864629.895182 b21"
  const LaserScan& first = log_->scans.front();
  ExpectPoseValues(576.536523, 0.106594, -2.255213, first.pose_odom_laser, "first");
  ExpectPoseValues(576.536523, 0.106594, -2.255213, first.pose_odom_robot, "first");
  EXPECT_EQ(first.ranges_m[0], 1.40);
  EXPECT_EQ(first.ranges_m[23], 1.31);
  EXPECT_EQ(first.ranges_m[24], 81.91);  // no return
  EXPECT_FALSE(first.IsMaxRange(23));
  EXPECT_TRUE(first.IsMaxRange(24));
  EXPECT_EQ(first.ranges_m[28], 1.11);
  // "... 597.816512 -3.220376 -1.412351 597.816512 -3.220376 -1.412351 1134865053.892206 b21"
  const LaserScan& last = log_->scans.back();
  ExpectPoseValues(597.816512, -3.220376, -1.412351, last.pose_odom_laser, "last");
  ExpectPoseValues(597.816512, -3.220376, -1.412351, last.pose_odom_robot, "last");
  EXPECT_EQ(last.ranges_m[0], 3.98);
  EXPECT_EQ(last.ranges_m[360], 2.21);
}

TEST_F(MitCsailLogTest, NoReturnBeamsAreMaxRange) {
  size_t max_range = 0;
  for (const LaserScan& s : log_->scans) {
    for (size_t i = 0; i < s.ranges_m.size(); ++i) {
      if (s.IsMaxRange(i)) {
        ++max_range;
        EXPECT_EQ(s.ranges_m[i], 81.91);
      }
    }
  }
  EXPECT_EQ(max_range, 23711u);  // count of 81.91 in the file
}

TEST_F(MitCsailLogTest, EveryRelationTimestampIsAScanTimestamp) {
  std::ifstream in(DataPath("slam/mit-csail.relations"));
  ASSERT_TRUE(in) << "data/slam/mit-csail.relations is missing";
  std::vector<double> times;
  for (const LaserScan& s : log_->scans) times.push_back(s.time_s);
  int relations = 0;
  std::string line;
  while (std::getline(in, line)) {
    if (IsBlankOrComment(line)) continue;
    std::istringstream fields(line);
    double t1 = 0.0, t2 = 0.0;
    ASSERT_TRUE(fields >> t1 >> t2) << line;
    for (double t : {t1, t2}) {
      const auto it = std::lower_bound(times.begin(), times.end(), t - 1e-5);
      ASSERT_TRUE(it != times.end() && std::abs(*it - t) < 1e-5) << "no scan at " << t;
    }
    ++relations;
  }
  EXPECT_EQ(relations, 1172);
}

TEST_F(MitCsailLogTest, RoundTripsThroughFlaser) {
  // Export of the first 200 scans as FLASER reads back the same.
  RunLog part;
  for (size_t i = 0; i < 200; ++i) part.Add(log_->scans[i]);
  const std::string path = ScratchDir() + "/csail_part.clf.gz";
  CarmenWriteOptions options;
  options.laser_format = CarmenWriteOptions::LaserFormat::kFlaser;
  WriteCarmenLog(part, path, options);
  ExpectLogsEqual(part, ReadCarmenLog(path));
}

TEST_F(MitCsailLogTest, TruncatedGzipIsAnInputErrorNotACrash) {
  std::ifstream in(*path_, std::ios::binary);
  std::stringstream bytes;
  bytes << in.rdbuf();
  const std::string all = bytes.str();
  ASSERT_GT(all.size(), 100000u);
  const std::string cut = WriteScratchFile("cut.clf.gz", all.substr(0, all.size() / 3));
  EXPECT_TRUE(ThrowsInputError([&] { ReadCarmenLog(cut); }, {cut, ":"}));
  // Skipping malformed lines does not hide a corrupt file.
  CarmenReadOptions skip;
  skip.skip_malformed_lines = true;
  EXPECT_TRUE(ThrowsInputError([&] { ReadCarmenLog(cut, skip); }, {cut, "truncated or corrupt"}));
}

}  // namespace
}  // namespace sightline::io
