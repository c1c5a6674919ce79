#include "estimation/rbpf/motion_model.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "tests/support/test_support.h"

namespace sightline::rbpf {
namespace {

TEST(OdometryMotionModel, DecomposeThenApplyReproducesTheOdometry) {
  const Pose2 from(1.0, 2.0, 0.3), to(1.8, 2.5, -0.4);
  const OdometryIncrement u = Decompose(from, to);
  EXPECT_TRUE(testing::Pose2Near(to, ApplyIncrement(from, u), 1e-12, 1e-12));
  // Backwards motion keeps the rotations small.
  const Pose2 back = from * Pose2(-0.5, 0.0, 0.0);
  const OdometryIncrement b = Decompose(from, back);
  EXPECT_NEAR(b.trans, -0.5, 1e-12);
  EXPECT_NEAR(b.rot1, 0.0, 1e-12);
  EXPECT_TRUE(testing::Pose2Near(back, ApplyIncrement(from, b), 1e-12, 1e-12));
  // A turn in place is all rot2.
  const OdometryIncrement turn = Decompose(from, Pose2(1.0, 2.0, 1.3));
  EXPECT_EQ(turn.rot1, 0.0);
  EXPECT_NEAR(turn.rot2, 1.0, 1e-12);
}

TEST(OdometryMotionModel, SamplesHaveTheModelsMeanAndCovariance) {
  const OdometryMotionModel model({0.02, 0.01, 0.03, 0.005});
  const Pose2 start(0.5, -1.0, 0.7);
  const Pose2 odom_from(10.0, 3.0, -2.0), odom_to = odom_from * Pose2(0.8, 0.1, 0.25);
  Rng rng(11);
  const int n = 40000;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
  const Pose2 predicted = OdometryMotionModel::Predict(start, odom_from, odom_to);
  for (int i = 0; i < n; ++i) {
    const Pose2 s = model.Sample(start, odom_from, odom_to, rng);
    const Eigen::Vector3d d(s.x - predicted.x, s.y - predicted.y,
                            NormalizeAngle(s.yaw - predicted.yaw));
    mean += d / n;
    second += d * d.transpose() / n;
  }
  const Eigen::Matrix3d cov = second - mean * mean.transpose();
  const Eigen::Matrix3d expected = model.PredictionCovariance(start, odom_from, odom_to);
  EXPECT_LT(mean.head<2>().norm(), 0.01);
  // The linearized covariance matches the sampled one (small rotations).
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(cov(r, c), expected(r, c), 0.08 * expected.diagonal().maxCoeff()) << r << c;
    }
  }
}

TEST(OdometryMotionModel, LikelihoodPeaksAtThePredictionAndIsNormalized) {
  const OdometryMotionModel model({0.02, 0.01, 0.03, 0.005});
  const Pose2 from(0, 0, 0), odom_from(0, 0, 0), odom_to(1.0, 0.0, 0.1);
  const Pose2 mean = OdometryMotionModel::Predict(from, odom_from, odom_to);
  const double peak = model.LogLikelihood(from, mean, odom_from, odom_to);
  EXPECT_GT(peak, model.LogLikelihood(from, mean * Pose2(0.05, 0, 0), odom_from, odom_to));
  EXPECT_GT(peak, model.LogLikelihood(from, mean * Pose2(0, 0, 0.05), odom_from, odom_to));
  // Riemann sum of the density over a box of +-5 sigma is 1.
  const Eigen::Matrix3d cov = model.PredictionCovariance(from, odom_from, odom_to);
  const Eigen::Vector3d s = cov.diagonal().cwiseSqrt();
  const int k = 24;
  double total = 0.0;
  const Eigen::Vector3d h = 10.0 * s / k;
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j)
      for (int l = 0; l < k; ++l) {
        const Pose2 x(mean.x + (-5.0 + 10.0 * (i + 0.5) / k) * s.x(),
                      mean.y + (-5.0 + 10.0 * (j + 0.5) / k) * s.y(),
                      mean.yaw + (-5.0 + 10.0 * (l + 0.5) / k) * s.z());
        total += std::exp(model.LogLikelihood(from, x, odom_from, odom_to)) * h.prod();
      }
  EXPECT_NEAR(total, 1.0, 0.03);
}

}  // namespace
}  // namespace sightline::rbpf
