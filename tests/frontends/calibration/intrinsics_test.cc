// Intrinsic calibration on OpenCV's own chessboard samples (data/calib/,
// reference from OpenCV's test_calibration.py) and on rendered views of the
// robot target (known camera).
#include "frontends/calibration/intrinsics.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <opencv2/imgcodecs.hpp>

#include "frontends/sim/render.h"
#include "frontends/sim/world_gen.h"
#include "tests/support/test_support.h"

namespace sightline::calibration {
namespace {

using ::sightline::testing::DataPath;
using ::sightline::testing::ThrowsInputError;

std::vector<std::string> LeftImages() {
  std::vector<std::string> out;
  for (int i : {1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14}) {
    char name[32];
    std::snprintf(name, sizeof(name), "calib/left%02d.jpg", i);
    out.push_back(DataPath(name));
  }
  return out;
}

TEST(IntrinsicsTest, OpenCvChessboardSamplesGiveTheReferenceCalibration) {
  const BoardSpec board = ParseChessboardSpec("chessboard:9x6:0.025");
  const IntrinsicsResult r = CalibrateIntrinsicsFromFiles(LeftImages(), board, IntrinsicsOptions());
  std::printf(
      "chessboard: RMS %.6f px, fx %.4f fy %.4f cx %.4f cy %.4f, k %.5f %.5f %.6f %.6f %.5f\n",
      r.rms_px, r.camera.fx, r.camera.fy, r.camera.cx, r.camera.cy, r.camera.distortion[0],
      r.camera.distortion[1], r.camera.distortion[2], r.camera.distortion[3],
      r.camera.distortion[4]);
  EXPECT_EQ(r.views_used, 13);
  EXPECT_EQ(r.views_rejected, 0);
  EXPECT_EQ(r.points, 13 * 54);
  // OpenCV test_calibration.py: RMS 0.196334638034 +- 0.01; K diagonal
  // 532.80992189, 532.93346422.
  EXPECT_NEAR(r.rms_px, 0.196, 0.01);
  EXPECT_NEAR(r.camera.fx, 532.8, 0.005 * 532.8);
  EXPECT_NEAR(r.camera.fy, 532.9, 0.005 * 532.9);
  EXPECT_NEAR(r.camera.cx, 342.50, 2.0);
  EXPECT_NEAR(r.camera.cy, 233.89, 2.0);
  EXPECT_NEAR(r.camera.distortion[0], -0.2813, 0.01);
  EXPECT_EQ(r.camera.width, 640);
  EXPECT_EQ(r.camera.height, 480);
  for (const ViewReport& v : r.views) {
    EXPECT_TRUE(v.used) << v.name << ": " << v.reason;
    EXPECT_GT(v.rms_px, 0.05) << v.name;
    EXPECT_LT(v.rms_px, 0.5) << v.name;
  }
}

TEST(IntrinsicsTest, UnreadableAndBoardlessImagesAreSkippedAndCounted) {
  std::vector<std::string> paths = LeftImages();
  paths.resize(6);
  const std::string missing = ::sightline::testing::ScratchDir() + "/missing.jpg";
  const std::string blank = ::sightline::testing::ScratchDir() + "/blank.png";
  cv::imwrite(blank, cv::Mat(480, 640, CV_8UC1, cv::Scalar(128)));
  paths.insert(paths.begin() + 2, missing);
  paths.push_back(blank);
  paths.push_back(DataPath("apriltag/33369213973_9d9bb4cc96_c.jpg"));  // another size
  const IntrinsicsResult r = CalibrateIntrinsicsFromFiles(
      paths, ParseChessboardSpec("chessboard:9x6:0.025"), IntrinsicsOptions());
  EXPECT_EQ(r.views_used, 6);
  EXPECT_EQ(r.views_rejected, 3);
  ASSERT_EQ(r.views.size(), 9u);
  EXPECT_EQ(r.views[2].name, missing);
  EXPECT_FALSE(r.views[2].used);
  EXPECT_EQ(r.views[2].reason, "cannot read the image");
  EXPECT_EQ(r.views[7].reason, "chessboard 9x6 not found");
  EXPECT_NE(r.views[8].reason.find("differs from the first view's 640x480"), std::string::npos)
      << r.views[8].reason;
}

TEST(IntrinsicsTest, NoUsableViewIsAnError) {
  const std::string blank = ::sightline::testing::ScratchDir() + "/blank.png";
  cv::imwrite(blank, cv::Mat(480, 640, CV_8UC1, cv::Scalar(128)));
  EXPECT_TRUE(ThrowsInputError(
      [&] {
        CalibrateIntrinsicsFromFiles({blank, "/nonexistent.jpg"},
                                     ParseChessboardSpec("chessboard:9x6:0.025"),
                                     IntrinsicsOptions());
      },
      {"no usable view", "chessboard 9x6", "none of the 2 images"}));
}

// The robot's mast target as the board: rendered views of it with a known
// camera (frontends/sim/render.h) calibrate back to that camera.
TEST(IntrinsicsTest, RenderedViewsOfTheRobotTargetRecoverTheCamera) {
  const TargetModel target = sim::GenerateWorld({}).target;
  const sim::TagBitmaps bitmaps = sim::TagBitmaps::LoadTag36h11(DataPath("apriltag/tags"));
  CameraIntrinsics truth;
  truth.width = 640;
  truth.height = 480;
  truth.fx = 457.0;
  truth.fy = 455.0;
  truth.cx = 322.0;
  truth.cy = 236.0;
  truth.distortion = {-0.08, 0.01, 0.0, 0.0, 0.0};
  Rng rng(3);
  std::vector<CalibrationImage> images;
  const Eigen::Vector3d centre(0.0, 0.0, 0.6);
  for (int i = 0; i < 12; ++i) {
    const double yaw = (45.0 + 90.0 * (i % 4) + 8.0 * (i % 3) - 8.0) * M_PI / 180.0;
    const double distance = 0.8 + 0.15 * (i % 3);
    const double elevation = 0.15 + 0.2 * (i % 2);
    // Aim off the target so that it lands in different parts of the image.
    const Eigen::Vector3d aim =
        centre + Eigen::Vector3d(0.0, 0.25 * ((i / 4) - 1), 0.12 * ((i % 2) ? 1 : -1));
    const Eigen::Vector3d eye =
        centre + distance * Eigen::Vector3d(std::cos(elevation), 0.0, std::sin(elevation));
    const Pose3 pose_map_robot = Pose3FromPose2(Pose2(0.0, 0.0, yaw));
    const Pose3 pose_camera_target = LookAt(eye, aim).inverse() * pose_map_robot;
    images.push_back(
        {"view" + std::to_string(i), sim::RenderTargetView(truth, pose_camera_target, target,
                                                           bitmaps, sim::RenderOptions(), &rng)});
  }
  IntrinsicsOptions options;
  options.detector.refine_edges = true;
  options.fix_k3 = true;
  const IntrinsicsResult r = CalibrateIntrinsics(images, TagTargetBoard(target), options);
  std::printf(
      "tag target: %d views, %d points, RMS %.4f px, fx %.2f fy %.2f cx %.2f cy %.2f k1 %.4f "
      "k2 %.4f\n",
      r.views_used, r.points, r.rms_px, r.camera.fx, r.camera.fy, r.camera.cx, r.camera.cy,
      r.camera.distortion[0], r.camera.distortion[1]);
  EXPECT_EQ(r.views_used, 12);
  EXPECT_LT(r.rms_px, 0.4);
  EXPECT_NEAR(r.camera.fx, truth.fx, 0.01 * truth.fx);
  EXPECT_NEAR(r.camera.fy, truth.fy, 0.01 * truth.fy);
  EXPECT_NEAR(r.camera.cx, truth.cx, 5.0);
  EXPECT_NEAR(r.camera.cy, truth.cy, 5.0);
  EXPECT_NEAR(r.camera.distortion[0], truth.distortion[0], 0.03);
}

TEST(IntrinsicsTest, BoardSpecsAreParsedStrictly) {
  const BoardSpec b = ParseChessboardSpec("chessboard:9x6:0.025");
  EXPECT_EQ(b.cols, 9);
  EXPECT_EQ(b.rows, 6);
  EXPECT_DOUBLE_EQ(b.square_m, 0.025);
  EXPECT_TRUE(ThrowsInputError([] { ParseChessboardSpec("chess:9x6:0.025"); },
                               {"expected chessboard:COLSxROWS:SQUARE_M"}));
  EXPECT_TRUE(ThrowsInputError([] { ParseChessboardSpec("chessboard:9by6:0.025"); },
                               {"'9by6' is not COLSxROWS"}));
  EXPECT_TRUE(ThrowsInputError([] { ParseChessboardSpec("chessboard:9x6:-1"); },
                               {"'-1' is not a positive square size"}));
  EXPECT_TRUE(ThrowsInputError([] { ParseChessboardSpec("chessboard:9x6:0.025m"); },
                               {"not a positive square size"}));
  EXPECT_TRUE(
      ThrowsInputError([] { ParseChessboardSpec("chessboard:6x6:0.025"); }, {"square chessboard"}));
  EXPECT_TRUE(
      ThrowsInputError([] { ParseChessboardSpec("chessboard:1x6:0.025"); }, {"at least 2x2"}));
}

}  // namespace
}  // namespace sightline::calibration
