#include "frontends/io/tum.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "frontends/io/text_io.h"
#include "tests/support/test_support.h"

namespace sightline::io {
namespace {

using sightline::testing::Pose2Near;
using sightline::testing::Pose3Near;
using sightline::testing::ScratchDir;
using sightline::testing::ThrowsInputError;
using sightline::testing::WriteScratchFile;

std::vector<StampedPose> SampleTrajectory() {
  std::vector<StampedPose> poses;
  for (int i = 0; i < 50; ++i) {
    const double t = 1305031102.175304 + 0.1 * i;
    const Eigen::Matrix3d r = RotationFromRpy(0.01 * i, -0.02 * i, 0.13 * i - 3.0);
    poses.push_back(
        {t, MakePose3(Eigen::Vector3d(0.5 * i, -1.0 / (i + 1), 1.2), Eigen::Quaterniond(r))});
  }
  poses.push_back({poses.back().time_s, poses.back().pose});  // equal stamps are allowed
  return poses;
}

TEST(TumTest, RoundTrip) {
  const std::vector<StampedPose> poses = SampleTrajectory();
  const std::string path = ScratchDir() + "/traj.tum";
  WriteTumTrajectory(poses, path);
  const std::vector<StampedPose> back = ReadTumTrajectory(path);
  ASSERT_EQ(back.size(), poses.size());
  for (size_t i = 0; i < poses.size(); ++i) {
    EXPECT_EQ(back[i].time_s, poses[i].time_s);
    EXPECT_TRUE(Pose3Near(poses[i].pose, back[i].pose, 1e-12, 1e-12)) << "pose " << i;
  }
}

TEST(TumTest, WritesEvoHeaderAndEightFieldsPerLine) {
  const std::string path = ScratchDir() + "/traj.tum";
  WriteTumTrajectory({{1.5, Pose3::Identity()}}, path);
  EXPECT_EQ(ReadTextFile(path), "# timestamp x y z qx qy qz qw\n1.5 0 0 0 0 0 0 1\n");
}

TEST(TumTest, GzipRoundTrip) {
  const std::vector<StampedPose> poses = SampleTrajectory();
  const std::string path = ScratchDir() + "/traj.tum.gz";
  WriteTumTrajectory(poses, path);
  EXPECT_EQ(ReadTumTrajectory(path).size(), poses.size());
}

TEST(TumTest, ReadsCommentsBlankLinesTabsAndNormalisesRotation) {
  const std::string path = WriteScratchFile(
      "evo.txt",
      "# written by hand\n"
      "\n"
      "1.0 1 2 3 0 0 0 1\n"
      "   # indented comment\n"
      "2.0\t4 5 6\t0 0 0.70710678 0.70710678\r\n"
      "3.0 4 5 6 0 0 0.7072 0.7072\n");  // off unit norm by 1.6e-4: rounding, accepted
  const std::vector<StampedPose> poses = ReadTumTrajectory(path);
  ASSERT_EQ(poses.size(), 3u);
  EXPECT_EQ(poses[0].time_s, 1.0);
  EXPECT_EQ(poses[0].pose.translation(), Eigen::Vector3d(1, 2, 3));
  EXPECT_TRUE(Pose3Near(
      MakePose3(Eigen::Vector3d(4, 5, 6),
                Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()))),
      poses[1].pose, 1e-9, 1e-7));
  // Rotation part is orthonormal even though the file's quaternion was not unit.
  EXPECT_TRUE(poses[2].pose.linear().isUnitary(1e-12));
}

TEST(TumTest, Planar2dRoundTrip) {
  std::vector<StampedPose2> poses;
  for (int i = 0; i < 20; ++i) poses.push_back({10.0 + i, Pose2(0.3 * i, -0.1 * i, 0.4 * i - 3)});
  const std::string path = ScratchDir() + "/traj2d.tum";
  WriteTumTrajectory2d(poses, path);
  const std::vector<StampedPose2> back = ReadTumTrajectory2d(path);
  ASSERT_EQ(back.size(), poses.size());
  for (size_t i = 0; i < poses.size(); ++i) {
    EXPECT_EQ(back[i].time_s, poses[i].time_s);
    EXPECT_TRUE(Pose2Near(poses[i].pose, back[i].pose, 1e-12, 1e-12)) << i;
  }
  // z = 0: the 3D reader sees planar poses.
  for (const StampedPose& p : ReadTumTrajectory(path)) EXPECT_EQ(p.pose.translation().z(), 0.0);
}

struct BadTum {
  const char* name;
  const char* content;
  std::vector<std::string> fragments;
};

void PrintTo(const BadTum& bad, std::ostream* os) { *os << bad.name; }

class TumMalformedTest : public ::testing::TestWithParam<BadTum> {};

TEST_P(TumMalformedTest, ThrowsNamingFileLineAndProblem) {
  const BadTum& bad = GetParam();
  const std::string path = WriteScratchFile(std::string(bad.name) + ".tum", bad.content);
  std::vector<std::string> fragments = bad.fragments;
  fragments.push_back(path);
  EXPECT_TRUE(ThrowsInputError([&] { ReadTumTrajectory(path); }, fragments));
}

INSTANTIATE_TEST_SUITE_P(
    Cases, TumMalformedTest,
    ::testing::Values(
        BadTum{"truncated_unterminated",
               "# c\n1 0 0 0 0 0 0 1\n2 0 0 0 0 0",
               {":3:", "TUM pose", "expected 8 fields", "found 6", "truncated"}},
        BadTum{"too_few",
               "1 0 0 0 0 0 0 1\n2 0 0 0 0 0 1\n",
               {":2:", "expected 8 fields", "found 7", "truncated line?"}},
        BadTum{"too_many", "1 0 0 0 0 0 0 1 9\n", {":1:", "expected 8 fields", "found 9"}},
        BadTum{"nan", "# h\n\n1 0 nan 0 0 0 0 1\n", {":3:", "(y)", "'nan' is not a finite number"}},
        BadTum{"inf_time", "inf 0 0 0 0 0 0 1\n", {":1:", "(timestamp)", "not a finite number"}},
        BadTum{"bad_number",
               "1 0 0 0 0 0 0 1\n2 0 0 0 0 0 0 1x\n",
               {":2:", "field 8 (qw): '1x' is not a number"}},
        BadTum{
            "non_unit_quaternion", "1 0 0 0 0 0 0 2\n", {":1:", "quaternion", "has norm 2, not 1"}},
        BadTum{"zero_quaternion", "1 0 0 0 0 0 0 0\n", {":1:", "has norm 0"}},
        BadTum{"backwards",
               "5 0 0 0 0 0 0 1\n# comment\n4.5 0 0 0 0 0 0 1\n",
               {":3:", "timestamp 4.5 is before 5 on line 1", "must not decrease"}},
        BadTum{"empty", "", {"no poses"}},
        BadTum{"only_comments", "# timestamp x y z qx qy qz qw\n\n", {"no poses"}},
        BadTum{"binary", "\x1f\x8b garbage", {":1:"}}),
    [](const ::testing::TestParamInfo<BadTum>& p) { return std::string(p.param.name); });

TEST(TumTest, MissingFileThrows) {
  EXPECT_TRUE(ThrowsInputError([] { ReadTumTrajectory(ScratchDir() + "/none.tum"); },
                               {"none.tum", "cannot open"}));
}

TEST(TumTest, WriterRejectsUnreadableTrajectories) {
  const std::string path = ScratchDir() + "/bad.tum";
  EXPECT_TRUE(ThrowsInputError([&] { WriteTumTrajectory({}, path); }, {path, "no poses"}));
  Pose3 nan_pose = Pose3::Identity();
  nan_pose.translation().x() = NAN;
  EXPECT_TRUE(ThrowsInputError(
      [&] {
        WriteTumTrajectory({{1.0, nan_pose}}, path);
      },
      {path, "pose 0", "not finite"}));
  EXPECT_TRUE(ThrowsInputError(
      [&] {
        WriteTumTrajectory({{2.0, Pose3::Identity()}, {1.0, Pose3::Identity()}}, path);
      },
      {path, "pose 1", "backwards"}));
  EXPECT_FALSE(std::filesystem::exists(path));  // nothing half-written
}

}  // namespace
}  // namespace sightline::io
