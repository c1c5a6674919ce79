#include "estimation/rbpf/motion_model.h"

#include <Eigen/Cholesky>
#include <cmath>

namespace sightline::rbpf {

namespace {
// Floors of the variances (rad^2, m^2): 1 mm and 0.05 deg.
constexpr double kMinRotVariance = 1e-6 * 0.76;
constexpr double kMinTransVariance = 1e-6;

}  // namespace

OdometryIncrement Decompose(const Pose2& odom_from, const Pose2& odom_to) {
  OdometryIncrement u;
  const double dx = odom_to.x - odom_from.x;
  const double dy = odom_to.y - odom_from.y;
  u.trans = std::hypot(dx, dy);
  u.rot1 = u.trans < kMinTranslationForHeadingM
               ? 0.0
               : NormalizeAngle(std::atan2(dy, dx) - odom_from.yaw);
  // A robot that backs up: treat the motion as backwards translation so the
  // rotations stay small (Probabilistic Robotics leaves this case open).
  if (std::abs(u.rot1) > M_PI / 2) {
    u.rot1 = NormalizeAngle(u.rot1 + M_PI);
    u.trans = -u.trans;
  }
  u.rot2 = NormalizeAngle(odom_to.yaw - odom_from.yaw - u.rot1);
  return u;
}

Pose2 ApplyIncrement(const Pose2& pose, const OdometryIncrement& u) {
  const double heading = pose.yaw + u.rot1;
  return {pose.x + u.trans * std::cos(heading), pose.y + u.trans * std::sin(heading),
          heading + u.rot2};
}

std::array<double, 3> OdometryMotionModel::Variances(const OdometryIncrement& u) const {
  const double r1 = u.rot1 * u.rot1, t = u.trans * u.trans, r2 = u.rot2 * u.rot2;
  return {std::max(kMinRotVariance, alphas_[0] * r1 + alphas_[1] * t),
          std::max(kMinTransVariance, alphas_[2] * t + alphas_[3] * (r1 + r2)),
          std::max(kMinRotVariance, alphas_[0] * r2 + alphas_[1] * t)};
}

Pose2 OdometryMotionModel::Sample(const Pose2& pose, const Pose2& odom_from, const Pose2& odom_to,
                                  Rng& rng) const {
  const OdometryIncrement u = Decompose(odom_from, odom_to);
  const auto var = Variances(u);
  OdometryIncrement noisy;
  noisy.rot1 = u.rot1 + rng.Gaussian() * std::sqrt(var[0]);
  noisy.trans = u.trans + rng.Gaussian() * std::sqrt(var[1]);
  noisy.rot2 = u.rot2 + rng.Gaussian() * std::sqrt(var[2]);
  return ApplyIncrement(pose, noisy);
}

Pose2 OdometryMotionModel::Predict(const Pose2& pose, const Pose2& odom_from,
                                   const Pose2& odom_to) {
  return pose * Between(odom_from, odom_to);
}

Eigen::Matrix3d OdometryMotionModel::PredictionCovariance(const Pose2& from, const Pose2& odom_from,
                                                          const Pose2& odom_to) const {
  const OdometryIncrement u = Decompose(odom_from, odom_to);
  const auto var = Variances(u);
  const double h = from.yaw + u.rot1;
  Eigen::Matrix3d j;                              // columns: d/d rot1, d/d trans, d/d rot2
  j << -u.trans * std::sin(h), std::cos(h), 0.0,  //
      u.trans * std::cos(h), std::sin(h), 0.0,    //
      1.0, 0.0, 1.0;
  Eigen::Matrix3d cov = j * Eigen::Vector3d(var[0], var[1], var[2]).asDiagonal() * j.transpose();
  // A standing robot gives a rank-deficient J: keep a proper density.
  cov(0, 0) += kMinTransVariance;
  cov(1, 1) += kMinTransVariance;
  return cov;
}

double OdometryMotionModel::LogLikelihood(const Pose2& from, const Pose2& to,
                                          const Pose2& odom_from, const Pose2& odom_to) const {
  const Pose2 mean = Predict(from, odom_from, odom_to);
  const Eigen::Vector3d d(to.x - mean.x, to.y - mean.y, NormalizeAngle(to.yaw - mean.yaw));
  const Eigen::Matrix3d cov = PredictionCovariance(from, odom_from, odom_to);
  const Eigen::LLT<Eigen::Matrix3d> llt(cov);
  const Eigen::Vector3d w = llt.matrixL().solve(d);
  const double log_det = 2.0 * std::log(llt.matrixL().toDenseMatrix().diagonal().prod());
  return -0.5 * (w.squaredNorm() + log_det + 3.0 * std::log(2.0 * M_PI));
}

}  // namespace sightline::rbpf
