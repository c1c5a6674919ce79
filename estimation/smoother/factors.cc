#include "estimation/smoother/factors.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>

namespace sightline::smoother {

SeSyncWeights SeSyncWeights2(const Eigen::Matrix3d& information) {
  SeSyncWeights w;
  w.tau = 2.0 / information.topLeftCorner<2, 2>().inverse().trace();
  w.kappa = information(2, 2);
  return w;
}

SeSyncWeights SeSyncWeights3(const Eigen::Matrix<double, 6, 6>& information) {
  SeSyncWeights w;
  w.tau = 3.0 / information.topLeftCorner<3, 3>().inverse().trace();
  w.kappa = 3.0 / (2.0 * information.bottomRightCorner<3, 3>().inverse().trace());
  return w;
}

template <int N>
Eigen::Matrix<double, N, N> UpperCholesky(const Eigen::Matrix<double, N, N>& information) {
  return Eigen::LLT<Eigen::Matrix<double, N, N>>(information).matrixU();
}
template Eigen::Matrix<double, 3, 3> UpperCholesky<3>(const Eigen::Matrix<double, 3, 3>&);
template Eigen::Matrix<double, 6, 6> UpperCholesky<6>(const Eigen::Matrix<double, 6, 6>&);

Eigen::Vector3d G2oError2(const Pose2& a, const Pose2& b, const Pose2& z) {
  const Pose2 e = z.Inverse() * Between(a, b);
  return e.vector();
}

Eigen::Matrix<double, 6, 1> G2oError3(const Pose3& a, const Pose3& b, const Pose3& z) {
  const Pose3 e = z.inverse() * a.inverse() * b;
  Eigen::Quaterniond q(e.rotation());
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  Eigen::Matrix<double, 6, 1> v;
  v << e.translation(), q.vec();
  return v;
}

RelativePose2Factor::RelativePose2Factor(const Pose2& measurement,
                                         const Eigen::Matrix3d& information)
    : z_(measurement), sqrt_information_(UpperCholesky<3>(information)) {}

bool RelativePose2Factor::Evaluate(double const* const* parameters, double* residuals,
                                   double** jacobians) const {
  const double* a = parameters[0];
  const double* b = parameters[1];
  // e_t = R(phi)^T (t_b - t_a) with phi = yaw_a + yaw~, since R~^T R_a^T = R(phi)^T.
  const double phi = a[2] + z_.yaw;
  const double c = std::cos(phi), s = std::sin(phi);
  const double dx = b[0] - a[0], dy = b[1] - a[1];
  const double tc = std::cos(z_.yaw), ts = std::sin(z_.yaw);
  Eigen::Vector3d e;
  e[0] = c * dx + s * dy - (tc * z_.x + ts * z_.y);
  e[1] = -s * dx + c * dy - (-ts * z_.x + tc * z_.y);
  e[2] = NormalizeAngle(b[2] - a[2] - z_.yaw);
  Eigen::Map<Eigen::Vector3d> map_residuals(residuals);
  map_residuals = sqrt_information_ * e;
  if (jacobians == nullptr) return true;
  // de/da = [[-c, -s, -s dx + c dy], [s, -c, -c dx - s dy], [0, 0, -1]],
  // de/db = [[c, s, 0], [-s, c, 0], [0, 0, 1]].
  if (jacobians[0] != nullptr) {
    Eigen::Matrix3d j;
    j << -c, -s, -s * dx + c * dy, s, -c, -c * dx - s * dy, 0, 0, -1;
    Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> map_jacobians0(jacobians[0]);
    map_jacobians0 = sqrt_information_ * j;
  }
  if (jacobians[1] != nullptr) {
    Eigen::Matrix3d j;
    j << c, s, 0, -s, c, 0, 0, 0, 1;
    Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> map_jacobians1(jacobians[1]);
    map_jacobians1 = sqrt_information_ * j;
  }
  return true;
}

SeSyncPose2Factor::SeSyncPose2Factor(const Pose2& measurement, const SeSyncWeights& weights)
    : z_(measurement),
      sqrt_tau_(std::sqrt(weights.tau)),
      sqrt_2kappa_(std::sqrt(2.0 * weights.kappa)) {}

bool SeSyncPose2Factor::Evaluate(double const* const* parameters, double* residuals,
                                 double** jacobians) const {
  const double* a = parameters[0];
  const double* b = parameters[1];
  const double ca = std::cos(a[2]), sa = std::sin(a[2]);
  const double phi = a[2] + z_.yaw;
  const double cp = std::cos(phi), sp = std::sin(phi);
  const double cb = std::cos(b[2]), sb = std::sin(b[2]);
  // R_a t~ and its derivative by yaw_a.
  const double rx = ca * z_.x - sa * z_.y, ry = sa * z_.x + ca * z_.y;
  residuals[0] = sqrt_tau_ * (b[0] - a[0] - rx);
  residuals[1] = sqrt_tau_ * (b[1] - a[1] - ry);
  residuals[2] = sqrt_2kappa_ * (cb - cp);
  residuals[3] = sqrt_2kappa_ * (sb - sp);
  if (jacobians == nullptr) return true;
  if (jacobians[0] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 4, 3, Eigen::RowMajor>> j(jacobians[0]);
    j << -sqrt_tau_, 0, sqrt_tau_ * ry,  //
        0, -sqrt_tau_, -sqrt_tau_ * rx,  //
        0, 0, sqrt_2kappa_ * sp,         //
        0, 0, -sqrt_2kappa_ * cp;
  }
  if (jacobians[1] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 4, 3, Eigen::RowMajor>> j(jacobians[1]);
    j << sqrt_tau_, 0, 0,          //
        0, sqrt_tau_, 0,           //
        0, 0, -sqrt_2kappa_ * sb,  //
        0, 0, sqrt_2kappa_ * cb;
  }
  return true;
}

}  // namespace sightline::smoother
