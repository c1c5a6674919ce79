// The target renderer: its bitmaps are libapriltag's tags, the detector finds
// the rendered corners where the camera model projects them (corner order and
// pixel convention), and the target pose comes back from rendered images
// within 1 cm / 0.5 deg at 3 m.
#include "frontends/sim/render.h"

#include <gtest/gtest.h>

extern "C" {
#include <apriltag.h>
#include <tag36h11.h>
}

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <opencv2/core.hpp>

#include "frontends/apriltag/detector.h"
#include "frontends/apriltag/target_pose.h"
#include "frontends/sim/world_gen.h"
#include "tests/support/test_support.h"

namespace sightline::sim {
namespace {

using ::sightline::testing::DataPath;

TagBitmaps Bitmaps() { return TagBitmaps::LoadTag36h11(DataPath("apriltag/tags")); }

// The mast of the generated and shipped worlds: four 0.2 m tags facing
// front, left, back and right, 0.12 m from the axis, 0.6 m up.
TargetModel Mast() { return GenerateWorld({}).target; }

// The hospital world's cam05: 800x600, f 571.26 px, with some distortion.
CameraIntrinsics Camera() {
  CameraIntrinsics k;
  k.width = 800;
  k.height = 600;
  k.fx = k.fy = 571.26;
  k.cx = 399.5;
  k.cy = 299.5;
  k.distortion = {-0.08, 0.01, 0.0, 0.0, 0.0};
  return k;
}

// A camera 'distance_m' from the tag centres (0.6 m up on the robot), 'elevation_rad'
// above them, looking at them; the robot turned by 'robot_yaw_rad'.
Pose3 CameraFromTarget(double distance_m, double robot_yaw_rad, double elevation_rad = 0.35) {
  const Pose3 pose_map_robot = Pose3FromPose2(Pose2(0.0, 0.0, robot_yaw_rad));
  const Eigen::Vector3d centre(0.0, 0.0, 0.6);
  const Pose3 pose_map_camera = LookAt(
      centre + distance_m * Eigen::Vector3d(std::cos(elevation_rad), 0.0, std::sin(elevation_rad)),
      centre);
  return pose_map_camera.inverse() * pose_map_robot;
}

// The detector as the simulated pipeline runs it: refine_edges on halves the
// corner error on rendered tags (rms 0.2 vs 0.4 px, see
// DetectorFindsTheProjectedCorners).
apriltag::DetectorOptions PipelineDetector() {
  apriltag::DetectorOptions o;
  o.refine_edges = true;
  return o;
}

std::vector<apriltag::TagCorners> Corners(const std::vector<apriltag::TagDetection>& found) {
  std::vector<apriltag::TagCorners> out;
  for (const auto& d : found) out.push_back({d.id, d.corners_px});
  return out;
}

TEST(RenderTest, BitmapsAreLibapriltagsTags) {
  const TagBitmaps bitmaps = Bitmaps();
  ASSERT_GE(bitmaps.size(), 4u);
  apriltag_family_t* family = tag36h11_create();
  for (int id = 0; id < static_cast<int>(bitmaps.size()); ++id) {
    const cv::Mat* ours = bitmaps.Find(id);
    ASSERT_NE(ours, nullptr) << id;
    image_u8_t* theirs = apriltag_to_image(family, id);
    ASSERT_EQ(theirs->width, 10);
    for (int y = 0; y < 10; ++y) {
      for (int x = 0; x < 10; ++x) {
        EXPECT_EQ(ours->at<uint8_t>(y, x) >= 128, theirs->buf[y * theirs->stride + x] >= 128)
            << "tag " << id << " cell " << x << "," << y;
      }
    }
    // image_u8_destroy is not exported by the Debian library; it frees these two.
    free(theirs->buf);
    free(theirs);
  }
  tag36h11_destroy(family);
}

// Detected corners against the projection of the true corners: no bias (the
// 0.5 px convention of detector.h), the right order, sub-pixel scatter.
TEST(RenderTest, DetectorFindsTheProjectedCorners) {
  const TagBitmaps bitmaps = Bitmaps();
  const TargetModel target = Mast();
  const CameraIntrinsics k = Camera();
  apriltag::TagDetector detector(PipelineDetector());
  Rng rng(7);
  Eigen::Vector2d bias = Eigen::Vector2d::Zero();
  double max_err = 0, sum_sq = 0;
  int n = 0;
  for (double range : {1.5, 3.0}) {
    for (double yaw : {0.0, 0.5, 2.4}) {
      const Pose3 pose = CameraFromTarget(range, yaw);
      RenderReport report;
      const cv::Mat image =
          RenderTargetView(k, pose, target, bitmaps, RenderOptions(), &rng, &report);
      ASSERT_EQ(image.type(), CV_8UC1);
      const auto found = detector.Detect(image);
      // Tags seen at grazing angles may be missed, never invented.
      EXPECT_GE(found.size(), 1u) << range << " " << yaw;
      EXPECT_LE(static_cast<int>(found.size()), report.tags_drawn) << range << " " << yaw;
      for (const auto& d : found) {
        const TargetTag* tag = target.FindTag(d.id);
        ASSERT_NE(tag, nullptr) << "false detection, id " << d.id;
        const auto corners = target.TagCornersInRobot(*tag);
        for (size_t c = 0; c < 4; ++c) {
          Eigen::Vector2d uv;
          ASSERT_TRUE(Project(k, pose * corners[c], &uv));
          const Eigen::Vector2d e = d.corners_px[c] - uv;
          bias += e;
          sum_sq += e.squaredNorm();
          max_err = std::max(max_err, e.norm());
          ++n;
        }
      }
    }
  }
  bias /= n;
  std::printf("rendered corners: %d, bias (%.4f, %.4f) px, rms %.4f px, max %.4f px\n", n, bias.x(),
              bias.y(), std::sqrt(sum_sq / n), max_err);
  EXPECT_GE(n, 6 * 4);
  EXPECT_LT(bias.norm(), 0.1);  // a wrong 0.5 px convention would give 0.71
  EXPECT_LT(std::sqrt(sum_sq / n), 0.3);
  EXPECT_LT(max_err, 1.0);
}

// At 3 m from the camera (20 deg above the tags), with the robot turned so
// that two tags face the camera: 1 cm / 0.5 deg. Face-on views see a single
// 0.2 m tag, whose rotation is weak (a planar target seen frontally): they
// must stay inside the 3-sigma bounds of the PnP covariance for the
// detector's measured corner noise.
TEST(RenderTest, TargetPoseFromRenderedImagesAtThreeMetres) {
  const TagBitmaps bitmaps = Bitmaps();
  const TargetModel target = Mast();
  const CameraIntrinsics k = Camera();
  apriltag::TagDetector detector(PipelineDetector());
  Rng rng(21);
  double max_t = 0, max_r = 0, max_t1 = 0, max_r1 = 0, render_ms = 0, detect_ms = 0;
  int views = 0;
  for (int deg = 0; deg < 360; deg += 15) {
    const double yaw = deg * M_PI / 180;
    const bool two_tags = deg % 90 == 30 || deg % 90 == 60;
    const bool face_on = deg % 90 == 0;
    if (!two_tags && !face_on) continue;
    const Pose3 truth = CameraFromTarget(3.0, yaw);
    const auto t0 = std::chrono::steady_clock::now();
    const cv::Mat image = RenderTargetView(k, truth, target, bitmaps, RenderOptions(), &rng);
    const auto t1 = std::chrono::steady_clock::now();
    const auto found = detector.Detect(image);
    const auto t2 = std::chrono::steady_clock::now();
    render_ms += std::chrono::duration<double, std::milli>(t1 - t0).count();
    detect_ms += std::chrono::duration<double, std::milli>(t2 - t1).count();
    ++views;
    apriltag::PnpOptions options;
    options.pixel_noise_stddev_px = 0.2;  // rms of DetectorFindsTheProjectedCorners
    const apriltag::PnpResult r = apriltag::EstimateTargetPose(k, target, Corners(found), options);
    ASSERT_TRUE(r.ok()) << deg << " deg: " << r.message;
    ASSERT_EQ(r.num_tags, two_tags ? 2 : 1) << deg << " deg";
    const double dt = (r.pose_camera_target.translation() - truth.translation()).norm();
    const double dr = RotationAngleBetween(r.pose_camera_target.linear(), truth.linear());
    if (two_tags) {
      EXPECT_LT(dt, 0.01) << deg << " deg";
      EXPECT_LT(dr, 0.5 * M_PI / 180) << deg << " deg";
      max_t = std::max(max_t, dt);
      max_r = std::max(max_r, dr);
    } else {
      const Eigen::Matrix<double, 6, 1> e = apriltag::PoseError(r.pose_camera_target, truth);
      for (int i = 0; i < 6; ++i) {
        EXPECT_LT(std::abs(e[i]), 3.0 * std::sqrt(r.covariance(i, i))) << deg << " deg, " << i;
      }
      max_t1 = std::max(max_t1, dt);
      max_r1 = std::max(max_r1, dr);
    }
  }
  std::printf(
      "3 m, two tags: max error %.2f mm, %.3f deg; one tag face-on: %.2f mm, %.3f deg; "
      "render %.1f ms, detect %.1f ms per 800x600 image (%d views)\n",
      1e3 * max_t, max_r * 180 / M_PI, 1e3 * max_t1, max_r1 * 180 / M_PI, render_ms / views,
      detect_ms / views, views);
}

TEST(RenderTest, SameSeedSameImageAndBadInputsAreErrors) {
  const TagBitmaps bitmaps = Bitmaps();
  const Pose3 pose = CameraFromTarget(2.0, 0.4);
  Rng a(5), b(5), c(6);
  const cv::Mat ia = RenderTargetView(Camera(), pose, Mast(), bitmaps, RenderOptions(), &a);
  const cv::Mat ib = RenderTargetView(Camera(), pose, Mast(), bitmaps, RenderOptions(), &b);
  const cv::Mat ic = RenderTargetView(Camera(), pose, Mast(), bitmaps, RenderOptions(), &c);
  EXPECT_EQ(cv::norm(ia, ib, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(ia, ic, cv::NORM_INF), 0.0);
  // Looking away: background only (noise free).
  RenderOptions clean;
  clean.noise_stddev = 0.0;
  const cv::Mat away =
      RenderTargetView(Camera(), Pose3::Identity(), Mast(), bitmaps, clean, nullptr);
  EXPECT_EQ(cv::countNonZero(away != 128), 0);

  TargetModel unknown = Mast();
  unknown.tags[0].id = 587;
  EXPECT_TRUE(::sightline::testing::ThrowsInputError(
      [&] { RenderTargetView(Camera(), pose, unknown, bitmaps, clean, nullptr); },
      {"no bitmap for tag 587"}));
  RenderOptions bad;
  bad.supersampling = 0;
  EXPECT_TRUE(::sightline::testing::ThrowsInputError(
      [&] { RenderTargetView(Camera(), pose, Mast(), bitmaps, bad, nullptr); }, {"supersampling"}));
  EXPECT_TRUE(::sightline::testing::ThrowsInputError(
      [&] { TagBitmaps::LoadTag36h11(::sightline::testing::ScratchDir()); }, {"no tag36_11"}));
}

TEST(RenderTest, UnprojectInvertsProjectRadTan) {
  CameraIntrinsics k = Camera();
  k.distortion = {-0.15, 0.03, 0.001, -0.002, 0.01};
  for (double x = -0.6; x <= 0.6; x += 0.2) {
    for (double y = -0.45; y <= 0.45; y += 0.15) {
      Eigen::Vector2d uv, xy;
      ASSERT_TRUE(Project(k, Eigen::Vector3d(x, y, 1.0), &uv));
      ASSERT_TRUE(UnprojectRadTan(k, uv, &xy));
      EXPECT_NEAR(xy.x(), x, 1e-10);
      EXPECT_NEAR(xy.y(), y, 1e-10);
    }
  }
}

}  // namespace
}  // namespace sightline::sim
