// Cost functions of the pose-graph smoother. Parameter blocks are laid out as
// in manifolds.h: SE(2) [x, y, yaw], SE(3) [t, q(x y z w)]. Every residual is
// scaled so that its squared norm is the term of the documented objective
// (Ceres then reports half of it; the smoother's Summary doubles it back).
//
// Two objectives for relative-pose edges a -> b with measurement Z = (t~, R~):
//  * Mahalanobis, g2o's error convention (g2o types_slam2d EdgeSE2 and
//    types_slam3d EdgeSE3 computeError): E = Z^-1 (X_a^-1 X_b),
//      2D: e = [R~^T (R_a^T (t_b - t_a) - t~); wrap(yaw_b - yaw_a - yaw~)]
//      3D: e = [t(E); vec(q(E))] with q(E) taken with w >= 0
//    and the cost e^T Omega e. The residual is r = U e with U the upper
//    Cholesky factor of Omega (U^T U = Omega); the lower factor L would give
//    e^T L^T L e, which is not e^T Omega e unless Omega is diagonal.
//  * SE-Sync's (Rosen et al., IJRR 2019, eq. 12, no factor 1/2):
//      kappa ||R_b - R_a R~||_F^2 + tau ||t_b - t_a - R_a t~||^2
//    with the isotropic weights of SeSyncWeights().
// The 2D factors are the hot loop of the g2o benchmarks and have analytic
// Jacobians (checked against numeric differentiation in the tests); the 3D
// ones and the camera factors use automatic differentiation.
#ifndef SIGHTLINE_ESTIMATION_SMOOTHER_FACTORS_H_
#define SIGHTLINE_ESTIMATION_SMOOTHER_FACTORS_H_

#include <ceres/autodiff_cost_function.h>
#include <ceres/sized_cost_function.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>

#include "estimation/geometry/camera_model.h"
#include "estimation/geometry/pose2.h"
#include "estimation/geometry/pose3.h"

namespace sightline::smoother {

// SE-Sync's isotropic edge weights from a g2o information matrix (Rosen et
// al. 2019, Sec. 6; SE-Sync's read_g2o_file): tau = d / tr(Omega_tt^-1) and
// kappa = Omega_33 in 2D, kappa = 3 / (2 tr(Omega_RR^-1)) in 3D. The
// translation-rotation cross terms are ignored.
struct SeSyncWeights {
  double kappa = 0.0;
  double tau = 0.0;
};
SeSyncWeights SeSyncWeights2(const Eigen::Matrix3d& information);
SeSyncWeights SeSyncWeights3(const Eigen::Matrix<double, 6, 6>& information);

// U with U^T U = information (the transpose of Eigen's LLT matrixL()).
// 'information' must be positive definite (the g2o reader checks it).
template <int N>
Eigen::Matrix<double, N, N> UpperCholesky(const Eigen::Matrix<double, N, N>& information);

// The g2o error of Z^-1 (a^-1 b) for plain poses, the reference the factors
// and tests are checked against.
Eigen::Vector3d G2oError2(const Pose2& a, const Pose2& b, const Pose2& z);
Eigen::Matrix<double, 6, 1> G2oError3(const Pose3& a, const Pose3& b, const Pose3& z);

// Mahalanobis SE(2) edge, residual r = U e (3), blocks a, b (3 each).
class RelativePose2Factor final : public ceres::SizedCostFunction<3, 3, 3> {
 public:
  RelativePose2Factor(const Pose2& measurement, const Eigen::Matrix3d& information);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  Pose2 z_;
  Eigen::Matrix3d sqrt_information_;  // U
};

// SE-Sync SE(2) edge, residual (4):
//   [sqrt(tau) (t_b - t_a - R_a t~);  sqrt(2 kappa) (c(yaw_b) - c(yaw_a + yaw~), s(..) - s(..))]
// using ||R(u) - R(v)||_F^2 = 2 ((cos u - cos v)^2 + (sin u - sin v)^2).
class SeSyncPose2Factor final : public ceres::SizedCostFunction<4, 3, 3> {
 public:
  SeSyncPose2Factor(const Pose2& measurement, const SeSyncWeights& weights);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  Pose2 z_;
  double sqrt_tau_, sqrt_2kappa_;
};

// Prior on an SE(2) pose, g2o convention with X_a = identity:
//   e = [R~^T (t - t~); wrap(yaw - yaw~)],  r = U e.
struct Pose2PriorError {
  Pose2PriorError(const Pose2& prior, const Eigen::Matrix3d& information)
      : z(prior), sqrt_information(UpperCholesky<3>(information)) {}
  template <typename T>
  bool operator()(const T* x, T* residual) const {
    const T c = T(std::cos(z.yaw)), s = T(std::sin(z.yaw));
    const T dx = x[0] - T(z.x), dy = x[1] - T(z.y);
    Eigen::Matrix<T, 3, 1> e(c * dx + s * dy, -s * dx + c * dy, x[2] - T(z.yaw));
    using std::floor;
    e[2] -= T(2.0 * M_PI) * floor((e[2] + T(M_PI)) / T(2.0 * M_PI));
    Eigen::Map<Eigen::Matrix<T, 3, 1>> map_residual(residual);
    map_residual = sqrt_information.cast<T>() * e;
    return true;
  }
  Pose2 z;
  Eigen::Matrix3d sqrt_information;
};

// Mahalanobis SE(3) edge in g2o's convention, residual r = U e (6).
struct RelativePose3Error {
  RelativePose3Error(const Pose3& measurement, const Eigen::Matrix<double, 6, 6>& information)
      : t_z(measurement.translation()),
        q_z_inverse(Eigen::Quaterniond(measurement.rotation()).conjugate()),
        sqrt_information(UpperCholesky<6>(information)) {}
  template <typename T>
  bool operator()(const T* a, const T* b, T* residual) const {
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> t_a(a), t_b(b);
    const Eigen::Map<const Eigen::Quaternion<T>> q_a(a + 3), q_b(b + 3);
    const Eigen::Quaternion<T> q_ab = q_a.conjugate() * q_b;
    const Eigen::Quaternion<T> q_zi = q_z_inverse.cast<T>();
    const Eigen::Matrix<T, 3, 1> t_ab = q_a.conjugate() * (t_b - t_a);
    Eigen::Matrix<T, 6, 1> e;
    e.template head<3>() = q_zi * (t_ab - t_z.cast<T>());
    const Eigen::Quaternion<T> q_e = q_zi * q_ab;
    // g2o (toVectorMQT) normalises the quaternion to w >= 0 before taking
    // its vector part, so the error is continuous through q ~ -q.
    e.template tail<3>() = q_e.w() < T(0) ? Eigen::Matrix<T, 3, 1>(-q_e.vec()) : q_e.vec();
    Eigen::Map<Eigen::Matrix<T, 6, 1>> map_residual(residual);
    map_residual = sqrt_information.cast<T>() * e;
    return true;
  }
  Eigen::Vector3d t_z;
  Eigen::Quaterniond q_z_inverse;
  Eigen::Matrix<double, 6, 6> sqrt_information;
};

// SE-Sync SE(3) edge, residual (12):
//   [sqrt(tau) (t_b - t_a - R_a t~); sqrt(kappa) vec(R_b - R_a R~)].
struct SeSyncPose3Error {
  // The SE-Sync edge cost (Rosen et al. 2019, Eq. 4)
  //   tau ||t_b - t_a - R_a t_z||^2 + kappa ||R_b - R_a R_z||_F^2
  // in 6 residuals instead of 12: with E = R_z^T R_a^T R_b, a rotation by
  // theta, ||R_b - R_a R_z||_F^2 = ||E - I||_F^2 = 4 - 4 cos(theta)
  // = 8 sin^2(theta / 2) = 8 |vec(q_E)|^2 for the unit quaternion q_E
  // (taken with w >= 0). The cost is the same function of the poses; the
  // Jacobian has half the rows, which halves the cost of forming J^T J.
  SeSyncPose3Error(const Pose3& measurement, const SeSyncWeights& weights)
      : t_z(measurement.translation()),
        q_z_inverse(Eigen::Quaterniond(measurement.rotation()).conjugate()),
        sqrt_tau(std::sqrt(weights.tau)),
        rotation_scale(std::sqrt(8.0 * weights.kappa)) {}
  template <typename T>
  bool operator()(const T* a, const T* b, T* residual) const {
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> t_a(a), t_b(b);
    const Eigen::Map<const Eigen::Quaternion<T>> q_a(a + 3), q_b(b + 3);
    Eigen::Map<Eigen::Matrix<T, 3, 1>> map_residual(residual);
    map_residual = T(sqrt_tau) * (t_b - t_a - q_a * t_z.cast<T>());
    const Eigen::Quaternion<T> e = q_z_inverse.cast<T>() * q_a.conjugate() * q_b;
    const T sign = e.w() < T(0) ? T(-1) : T(1);
    Eigen::Map<Eigen::Matrix<T, 3, 1>> map_residual_rotation(residual + 3);
    map_residual_rotation = (T(rotation_scale) * sign) * e.vec();
    return true;
  }
  Eigen::Vector3d t_z;
  Eigen::Quaterniond q_z_inverse;
  double sqrt_tau, rotation_scale;
};

// Prior on an SE(3) pose in g2o's convention (X_a = identity), r = U e.
struct Pose3PriorError {
  Pose3PriorError(const Pose3& prior, const Eigen::Matrix<double, 6, 6>& information)
      : edge(prior, information) {}
  template <typename T>
  bool operator()(const T* x, T* residual) const {
    const T identity[7] = {T(0), T(0), T(0), T(0), T(0), T(0), T(1)};
    return edge(identity, x, residual);
  }
  RelativePose3Error edge;
};

// One target corner seen by a camera (the detection factor of DESIGN.md):
//   p_map    = Lift(pose_map_robot) * T_robot_target * p_target
//   p_camera = T_map_camera^-1 * p_map
//   r        = (ProjectRadTan(K, p_camera) - uv) / sigma_px            (2)
// Blocks: pose_map_robot (SE2, the robot on the floor plane z = 0),
// T_map_camera (SE3), T_robot_target (SE3; hold it constant when the target
// mount is known). The intrinsics are fixed data. A corner behind the camera
// makes the evaluation fail, so Ceres rejects that step.
struct CornerReprojectionError {
  CornerReprojectionError(const CameraIntrinsics& intrinsics, const Eigen::Vector3d& corner_target,
                          const Eigen::Vector2d& uv_observed, double pixel_sigma)
      : params(intrinsics.Params()),
        p_target(corner_target),
        uv(uv_observed),
        sigma_px(pixel_sigma) {}
  template <typename T>
  bool operator()(const T* pose_map_robot, const T* map_camera, const T* robot_target,
                  T* residual) const {
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> t_rt(robot_target), t_mc(map_camera);
    const Eigen::Map<const Eigen::Quaternion<T>> q_rt(robot_target + 3), q_mc(map_camera + 3);
    const Eigen::Matrix<T, 3, 1> p_robot = q_rt * p_target.cast<T>() + t_rt;
    using std::cos;
    using std::sin;
    const T c = cos(pose_map_robot[2]), s = sin(pose_map_robot[2]);
    const Eigen::Matrix<T, 3, 1> p_map(c * p_robot[0] - s * p_robot[1] + pose_map_robot[0],
                                       s * p_robot[0] + c * p_robot[1] + pose_map_robot[1],
                                       p_robot[2]);
    const Eigen::Matrix<T, 3, 1> p_camera = q_mc.conjugate() * (p_map - t_mc);
    std::array<T, CameraIntrinsics::kNumParams> k;
    for (int i = 0; i < CameraIntrinsics::kNumParams; ++i) k[i] = T(params[i]);
    T projected[2];
    if (!ProjectRadTan(k.data(), p_camera.data(), projected)) return false;
    residual[0] = (projected[0] - T(uv.x())) / T(sigma_px);
    residual[1] = (projected[1] - T(uv.y())) / T(sigma_px);
    return true;
  }
  std::array<double, CameraIntrinsics::kNumParams> params;
  Eigen::Vector3d p_target;
  Eigen::Vector2d uv;
  double sigma_px;
};

}  // namespace sightline::smoother

#endif  // SIGHTLINE_ESTIMATION_SMOOTHER_FACTORS_H_
