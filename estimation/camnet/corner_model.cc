#include "estimation/camnet/corner_model.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "estimation/camnet/lie.h"

namespace sightline::camnet {

bool ProjectWithJacobian(const CameraIntrinsics& k, const Eigen::Vector3d& p_camera,
                         Eigen::Vector2d* uv, Eigen::Matrix<double, 2, 3>* d_uv_d_p) {
  const auto params = k.Params();
  if (!ProjectRadTan(params.data(), p_camera.data(), uv->data())) return false;
  if (d_uv_d_p == nullptr) return true;
  // Chain rule through camera_model.h's formula: (X, Y, Z) -> (x', y') ->
  // (x'', y'') -> (u, v).
  const double z_inv = 1.0 / p_camera.z();
  const double xp = p_camera.x() * z_inv, yp = p_camera.y() * z_inv;
  Eigen::Matrix<double, 2, 3> d_n_d_p;
  d_n_d_p << z_inv, 0.0, -xp * z_inv, 0.0, z_inv, -yp * z_inv;
  const double k1 = k.distortion[0], k2 = k.distortion[1], p1 = k.distortion[2],
               p2 = k.distortion[3], k3 = k.distortion[4];
  const double r2 = xp * xp + yp * yp;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double d_radial = k1 + r2 * (2.0 * k2 + 3.0 * r2 * k3);  // d radial / d r2
  Eigen::Matrix2d d_d_d_n;                                       // d (x'', y'') / d (x', y')
  d_d_d_n(0, 0) = radial + 2.0 * xp * xp * d_radial + 2.0 * p1 * yp + 6.0 * p2 * xp;
  d_d_d_n(0, 1) = 2.0 * xp * yp * d_radial + 2.0 * p1 * xp + 2.0 * p2 * yp;
  d_d_d_n(1, 0) = 2.0 * xp * yp * d_radial + 2.0 * p1 * xp + 2.0 * p2 * yp;
  d_d_d_n(1, 1) = radial + 2.0 * yp * yp * d_radial + 6.0 * p1 * yp + 2.0 * p2 * xp;
  const Eigen::Matrix2d f = Eigen::Vector2d(k.fx, k.fy).asDiagonal();
  *d_uv_d_p = f * d_d_d_n * d_n_d_p;
  return true;
}

Eigen::Matrix<double, 3, 6> PointInCameraJacobian(const Pose3& pose_frame_camera,
                                                  const Eigen::Vector3d& p_camera) {
  // p_c(delta) = Exp(dtheta)^T R^T (p - t - dp) ~ p_c - R^T dp + [p_c]x dtheta.
  Eigen::Matrix<double, 3, 6> j;
  j.leftCols<3>() = -pose_frame_camera.linear().transpose();
  j.rightCols<3>() = Skew(p_camera);
  return j;
}

bool PredictCorners(const Pose2& pose_map_robot, const Pose3& pose_map_camera,
                    const CameraIntrinsics& intrinsics,
                    const std::vector<Eigen::Vector3d>& points_robot, Eigen::VectorXd* h,
                    Eigen::MatrixXd* h_robot, Eigen::MatrixXd* h_camera) {
  const int n = static_cast<int>(points_robot.size());
  h->resize(2 * n);
  h_robot->resize(2 * n, 3);
  h_camera->resize(2 * n, 6);
  const Pose3 map_robot = Pose3FromPose2(pose_map_robot);
  const Pose3 camera_map = pose_map_camera.inverse();
  const Eigen::Matrix3d r_camera_map = pose_map_camera.linear().transpose();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d rotated = map_robot.linear() * points_robot[static_cast<size_t>(i)];
    const Eigen::Vector3d p_camera = camera_map * (rotated + map_robot.translation());
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 3> d_uv;
    if (!ProjectWithJacobian(intrinsics, p_camera, &uv, &d_uv)) return false;
    h->segment<2>(2 * i) = uv;
    Eigen::Matrix3d d_map = Eigen::Matrix3d::Zero();
    d_map(0, 0) = 1.0;
    d_map(1, 1) = 1.0;
    d_map(0, 2) = -rotated.y();
    d_map(1, 2) = rotated.x();
    h_robot->block<2, 3>(2 * i, 0) = d_uv * r_camera_map * d_map;
    h_camera->block<2, 6>(2 * i, 0) = d_uv * PointInCameraJacobian(pose_map_camera, p_camera);
  }
  return true;
}

Pose3 RetractCameraPose(const Pose3& pose_frame_camera, const Vector6d& delta) {
  Pose3 out = Pose3::Identity();
  out.translation() = pose_frame_camera.translation() + delta.head<3>();
  out.linear() = Orthonormalize(pose_frame_camera.linear() * ExpSO3(delta.tail<3>()));
  return out;
}

Vector6d CameraPoseError(const Pose3& estimate, const Pose3& truth) {
  Vector6d e;
  e.head<3>() = truth.translation() - estimate.translation();
  e.tail<3>() = LogSO3(estimate.linear().transpose() * truth.linear());
  return e;
}

Eigen::Vector2d UndistortPixel(const CameraIntrinsics& k, const Eigen::Vector2d& uv) {
  return UndistortNormalized(k, Eigen::Vector2d((uv.x() - k.cx) / k.fx, (uv.y() - k.cy) / k.fy),
                             30);
}

bool CornersDegenerate(const std::array<Eigen::Vector2d, 4>& corners_px, double min_spread_px,
                       std::string* why) {
  for (int a = 0; a < 4; ++a) {
    for (int b = a + 1; b < 4; ++b) {
      const Eigen::Vector2d ab = corners_px[b] - corners_px[a];
      const double length = ab.norm();
      if (length < min_spread_px) {
        if (why != nullptr) {
          *why = "corners " + std::to_string(a) + " and " + std::to_string(b) + " coincide";
        }
        return true;
      }
      for (int c = 0; c < 4; ++c) {
        if (c == a || c == b) continue;
        const Eigen::Vector2d ac = corners_px[c] - corners_px[a];
        const double distance = std::abs(ab.x() * ac.y() - ab.y() * ac.x()) / length;
        if (distance < min_spread_px) {
          if (why != nullptr) {
            *why = "corners " + std::to_string(a) + ", " + std::to_string(b) + ", " +
                   std::to_string(c) + " are collinear";
          }
          return true;
        }
      }
    }
  }
  return false;
}

bool RobotPoseFromCamera(const Pose3& pose_map_camera, const Matrix6d& camera_covariance,
                         const CameraIntrinsics& intrinsics,
                         const std::vector<Eigen::Vector3d>& points_robot,
                         const std::vector<Eigen::Vector2d>& pixels_px, double pixel_stddev_px,
                         const Pose2& guess, ImpliedRobotPose* result, std::string* why) {
  const auto fail = [&](const std::string& w) {
    if (why) *why = w;
    return false;
  };
  if (points_robot.size() != pixels_px.size() || points_robot.size() < 2) {
    return fail("need at least 2 corners, one pixel each");
  }
  const int dim = static_cast<int>(2 * pixels_px.size());
  Eigen::VectorXd z(dim);
  for (size_t i = 0; i < pixels_px.size(); ++i)
    z.segment<2>(2 * static_cast<int>(i)) = pixels_px[i];
  Pose2 x = guess;
  Eigen::VectorXd h;
  Eigen::MatrixXd h_robot, h_camera;
  // Gauss-Newton, each step halved until the cost falls. With the camera
  // off its estimate the residual stays large and the iteration zigzags
  // slowly (Gauss-Newton's neglected second-order term): it stops once the
  // step is far inside the result's own standard deviations.
  const auto covariance_at = [&](const Eigen::MatrixXd& hr, const Eigen::MatrixXd& hc) {
    const Eigen::Matrix3d jtj = hr.transpose() * hr;
    const Eigen::MatrixXd a = jtj.ldlt().solve(hr.transpose());  // 3 x 2n
    const Eigen::MatrixXd pixel_cov =
        pixel_stddev_px * pixel_stddev_px * Eigen::MatrixXd::Identity(dim, dim) +
        hc * camera_covariance * hc.transpose();
    const Eigen::Matrix3d c = a * pixel_cov * a.transpose();
    return Eigen::Matrix3d(0.5 * (c + c.transpose()));
  };
  constexpr int kMaxIterations = 100;
  bool converged = false;
  for (int it = 0; it < kMaxIterations && !converged; ++it) {
    if (!PredictCorners(x, pose_map_camera, intrinsics, points_robot, &h, &h_robot, &h_camera)) {
      return fail("a corner falls behind the camera");
    }
    const Eigen::Matrix3d jtj = h_robot.transpose() * h_robot;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(jtj);
    if (eig.info() != Eigen::Success ||
        !(eig.eigenvalues().minCoeff() > 1e-12 * eig.eigenvalues().maxCoeff())) {
      return fail("the pixels do not determine the robot's pose");
    }
    const Eigen::Matrix3d cov = covariance_at(h_robot, h_camera);
    const double cost = (z - h).squaredNorm();
    Eigen::Vector3d step = jtj.ldlt().solve(h_robot.transpose() * (z - h));
    Eigen::VectorXd h_try;
    Eigen::MatrixXd unused_r, unused_c;
    for (int halving = 0; halving < 12; ++halving, step *= 0.5) {
      const Pose2 x_try(x.x + step.x(), x.y + step.y(), x.yaw + step.z());
      if (PredictCorners(x_try, pose_map_camera, intrinsics, points_robot, &h_try, &unused_r,
                         &unused_c) &&
          (z - h_try).squaredNorm() <= cost) {
        break;
      }
    }
    x = Pose2(x.x + step.x(), x.y + step.y(), x.yaw + step.z());
    converged = step.dot(cov.ldlt().solve(step)) < 1e-4;  // 0.01 sigma
  }
  if (!converged) return fail("Gauss-Newton did not converge");
  if (!PredictCorners(x, pose_map_camera, intrinsics, points_robot, &h, &h_robot, &h_camera)) {
    return fail("a corner falls behind the camera");
  }
  result->pose_map_robot = x;
  result->covariance = covariance_at(h_robot, h_camera);
  return true;
}

}  // namespace sightline::camnet
