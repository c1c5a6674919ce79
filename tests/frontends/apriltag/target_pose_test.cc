// Joint PnP of the robot target: exact recovery, the covariance's
// parameterization (numeric Jacobian), its consistency with Monte-Carlo
// scatter (NEES), and the degenerate cases.
#include "frontends/apriltag/target_pose.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <cstdio>

#include "estimation/geometry/random.h"
#include "frontends/sim/world_gen.h"
#include "tests/support/test_support.h"

namespace sightline::apriltag {
namespace {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

// The mast of the generated and shipped worlds: four 0.2 m tags facing
// front, left, back and right, 0.12 m from the axis, 0.6 m up.
TargetModel Mast() { return sim::GenerateWorld({}).target; }

CameraIntrinsics Camera() {
  CameraIntrinsics k;
  k.width = 640;
  k.height = 480;
  k.fx = 457.0;
  k.fy = 457.0;
  k.cx = 319.5;
  k.cy = 239.5;
  k.distortion = {-0.08, 0.01, 0.0005, -0.0003, 0.0};
  return k;
}

// A camera 'range_m' from the mast, 2.6 m up, looking at the tags; the robot
// turned so that the camera sees tags 0 and 1 obliquely.
Pose3 CameraFromTarget(double range_m, double robot_yaw_rad) {
  const Pose3 pose_map_robot = Pose3FromPose2(Pose2(0.0, 0.0, robot_yaw_rad));
  const Pose3 pose_map_camera =
      LookAt(Eigen::Vector3d(range_m, 0.0, 2.0), Eigen::Vector3d(0.0, 0.0, 0.6));
  return pose_map_camera.inverse() * pose_map_robot;
}

std::vector<TagCorners> Observe(const CameraIntrinsics& k, const TargetModel& target,
                                const Pose3& pose_camera_target, double noise_px, Rng* rng) {
  std::vector<TagCorners> out;
  for (const TargetTag& tag : target.tags) {
    const Pose3 pose_camera_tag = pose_camera_target * tag.pose_robot_tag;
    if (!(pose_camera_tag.inverse().translation().z() < 0.0)) continue;  // faces away
    TagCorners tc;
    tc.tag_id = tag.id;
    const auto corners = target.TagCornersInRobot(tag);
    for (size_t c = 0; c < 4; ++c) {
      Eigen::Vector2d uv;
      EXPECT_TRUE(Project(k, pose_camera_target * corners[c], &uv));
      if (rng) uv += Eigen::Vector2d(rng->Gaussian(), rng->Gaussian()) * noise_px;
      tc.corners_px[c] = uv;
    }
    out.push_back(tc);
  }
  return out;
}

TEST(TargetPoseTest, RecoversTheExactPoseFromNoiseFreeCorners) {
  const TargetModel target = Mast();
  for (double yaw : {0.0, 0.7, 2.5, -2.0}) {
    const Pose3 truth = CameraFromTarget(3.0, yaw);
    const auto tags = Observe(Camera(), target, truth, 0.0, nullptr);
    const PnpResult r = EstimateTargetPose(Camera(), target, tags, PnpOptions());
    ASSERT_TRUE(r.ok()) << r.message;
    EXPECT_EQ(r.num_tags, static_cast<int>(tags.size()));
    EXPECT_EQ(r.num_points, 4 * r.num_tags);
    EXPECT_LT(r.rms_px, 1e-6);
    EXPECT_TRUE(::sightline::testing::Pose3Near(truth, r.pose_camera_target, 1e-7, 1e-7))
        << "yaw " << yaw;
  }
}

// The covariance is sigma^2 (J^T J)^-1 with J the derivative of the corners
// with respect to (dt, dtheta) applied as t + dt, R Exp(dtheta): rebuilt
// here with central differences.
TEST(TargetPoseTest, CovarianceMatchesTheStatedParameterization) {
  const TargetModel target = Mast();
  const CameraIntrinsics k = Camera();
  const Pose3 truth = CameraFromTarget(3.0, 0.7);
  const auto tags = Observe(k, target, truth, 0.0, nullptr);
  PnpOptions options;
  options.pixel_noise_stddev_px = 0.7;
  const PnpResult r = EstimateTargetPose(k, target, tags, options);
  ASSERT_TRUE(r.ok());
  std::vector<Eigen::Vector3d> points;
  for (const TagCorners& tc : tags) {
    const auto c = target.TagCornersInRobot(*target.FindTag(tc.tag_id));
    points.insert(points.end(), c.begin(), c.end());
  }
  auto project_all = [&](const Vector6d& d) {
    Pose3 p = r.pose_camera_target;
    p.translation() += d.head<3>();
    const double a = d.tail<3>().norm();
    if (a > 0) p.linear() = p.linear() * Eigen::AngleAxisd(a, d.tail<3>() / a).toRotationMatrix();
    Eigen::VectorXd uv(2 * points.size());
    for (size_t i = 0; i < points.size(); ++i) {
      Eigen::Vector2d q;
      Project(k, p * points[i], &q);
      uv.segment<2>(static_cast<Eigen::Index>(2 * i)) = q;
    }
    return uv;
  };
  Eigen::MatrixXd j(2 * points.size(), 6);
  const double h = 1e-6;
  for (int c = 0; c < 6; ++c) {
    Vector6d d = Vector6d::Zero();
    d[c] = h;
    j.col(c) = (project_all(d) - project_all(-d)) / (2 * h);
  }
  const Matrix6d expected = 0.49 * (j.transpose() * j).inverse();
  for (int a = 0; a < 6; ++a) {
    for (int b = 0; b < 6; ++b) {
      const double scale = std::sqrt(expected(a, a) * expected(b, b));
      EXPECT_NEAR(r.covariance(a, b), expected(a, b), 1e-5 * scale) << a << "," << b;
    }
  }
}

// Wilson-Hilferty approximation of the chi-square quantile.
double ChiSquareQuantile(double dof, double z) {
  const double a = 2.0 / (9.0 * dof);
  return dof * std::pow(1.0 - a + z * std::sqrt(a), 3.0);
}

// Normalized estimation error squared over seeded noise: its mean over M
// trials times M is chi-square with 6 M degrees of freedom when the
// covariance is right (Bar-Shalom, Li, Kirubarajan 2001, Sec. 5.4.2).
void CheckNees(double range_m, double yaw_rad, double sigma_px, uint64_t seed) {
  const TargetModel target = Mast();
  const CameraIntrinsics k = Camera();
  const Pose3 truth = CameraFromTarget(range_m, yaw_rad);
  PnpOptions options;
  options.pixel_noise_stddev_px = sigma_px;
  constexpr int kTrials = 400;
  Rng rng(seed);
  double nees_sum = 0;
  Vector6d err_sq = Vector6d::Zero(), var_sum = Vector6d::Zero();
  for (int t = 0; t < kTrials; ++t) {
    const auto tags = Observe(k, target, truth, sigma_px, &rng);
    const PnpResult r = EstimateTargetPose(k, target, tags, options);
    ASSERT_TRUE(r.ok()) << r.message;
    const Vector6d e = PoseError(r.pose_camera_target, truth);
    nees_sum += e.dot(r.covariance.ldlt().solve(e));
    err_sq += e.cwiseAbs2();
    var_sum += r.covariance.diagonal();
  }
  const double nees = nees_sum / kTrials;
  const double lo = ChiSquareQuantile(6.0 * kTrials, -1.959964) / kTrials;
  const double hi = ChiSquareQuantile(6.0 * kTrials, 1.959964) / kTrials;
  std::printf(
      "range %.1f m yaw %.2f sigma %.2f px: NEES %.3f (95%% bounds [%.3f, %.3f]); "
      "std t %.2f %.2f %.2f mm, rot %.3f %.3f %.3f deg (predicted %.2f %.2f %.2f mm)\n",
      range_m, yaw_rad, sigma_px, nees, lo, hi, 1e3 * std::sqrt(err_sq[0] / kTrials),
      1e3 * std::sqrt(err_sq[1] / kTrials), 1e3 * std::sqrt(err_sq[2] / kTrials),
      180 / M_PI * std::sqrt(err_sq[3] / kTrials), 180 / M_PI * std::sqrt(err_sq[4] / kTrials),
      180 / M_PI * std::sqrt(err_sq[5] / kTrials), 1e3 * std::sqrt(var_sum[0] / kTrials),
      1e3 * std::sqrt(var_sum[1] / kTrials), 1e3 * std::sqrt(var_sum[2] / kTrials));
  EXPECT_GT(nees, lo);
  EXPECT_LT(nees, hi);
}

TEST(TargetPoseTest, CovarianceIsConsistentWithMonteCarloScatterTwoTags) {
  CheckNees(3.0, 0.7, 0.5, 11);
}

TEST(TargetPoseTest, CovarianceIsConsistentWithMonteCarloScatterOneTagClose) {
  CheckNees(1.5, 0.0, 0.3, 12);
}

TEST(TargetPoseTest, TooFewCollinearAndUnknownTagsAreReported) {
  const CameraIntrinsics k = Camera();
  const TargetModel target = Mast();
  // Three points: no pose.
  std::vector<Eigen::Vector3d> pts = {{0, 0, 0}, {0.1, 0, 0}, {0, 0.1, 0}};
  std::vector<Eigen::Vector2d> px = {{300, 200}, {340, 200}, {300, 240}};
  PnpResult r = SolvePnp(k, pts, px, PnpOptions());
  EXPECT_EQ(r.status, PnpStatus::kTooFewPoints);
  EXPECT_NE(r.message.find("at least 4 points, got 3"), std::string::npos) << r.message;

  // Five collinear object points.
  pts.clear();
  px.clear();
  for (int i = 0; i < 5; ++i) {
    pts.emplace_back(0.05 * i, 0.0, 0.0);
    px.emplace_back(300.0 + 10 * i, 200.0 + 3 * i);
  }
  r = SolvePnp(k, pts, px, PnpOptions());
  EXPECT_EQ(r.status, PnpStatus::kDegenerate);
  EXPECT_NE(r.message.find("collinear"), std::string::npos) << r.message;
  EXPECT_STREQ(PnpStatusName(r.status), "degenerate");

  // A tag whose corners were reported on one line.
  TagCorners flat;
  flat.tag_id = 0;
  flat.corners_px = {Eigen::Vector2d(300, 200), Eigen::Vector2d(310, 200),
                     Eigen::Vector2d(320, 200), Eigen::Vector2d(330, 200)};
  r = EstimateTargetPose(k, target, {flat}, PnpOptions());
  EXPECT_EQ(r.status, PnpStatus::kDegenerate);
  EXPECT_NE(r.message.find("image points are collinear"), std::string::npos) << r.message;

  // Tags not on the target are ignored and counted.
  const Pose3 truth = CameraFromTarget(3.0, 0.7);
  auto tags = Observe(k, target, truth, 0.0, nullptr);
  TagCorners stranger = tags[0];
  stranger.tag_id = 17;
  tags.push_back(stranger);
  tags.push_back(tags[0]);  // a repeat
  r = EstimateTargetPose(k, target, tags, PnpOptions());
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.num_ignored_tags, 2);
  EXPECT_EQ(r.num_tags, 2);
  r = EstimateTargetPose(k, target, {stranger}, PnpOptions());
  EXPECT_EQ(r.status, PnpStatus::kTooFewPoints);
  EXPECT_NE(r.message.find("none of the 1 tags belongs to the target"), std::string::npos);
}

}  // namespace
}  // namespace sightline::apriltag
