#include "estimation/camnet/pose_solver.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>
#include <limits>
#include <utility>

#include "estimation/camnet/lie.h"
#include "frontends/sensors/robot_model.h"

namespace sightline::camnet {

namespace {

// Sum of squared reprojection errors, or infinity when a point is behind the
// camera. Fills the stacked Jacobian and residual when asked.
double Reprojection(const CameraIntrinsics& k, const Pose3& pose_frame_camera,
                    const std::vector<Eigen::Vector3d>& points,
                    const std::vector<Eigen::Vector2d>& pixels, Eigen::MatrixXd* jacobian,
                    Eigen::VectorXd* residual) {
  const Pose3 camera_frame = pose_frame_camera.inverse();
  if (jacobian != nullptr) {
    jacobian->resize(2 * points.size(), 6);
    residual->resize(2 * points.size());
  }
  double cost = 0.0;
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d p_camera = camera_frame * points[i];
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 3> d_uv;
    if (!ProjectWithJacobian(k, p_camera, &uv, jacobian != nullptr ? &d_uv : nullptr)) {
      return std::numeric_limits<double>::infinity();
    }
    const Eigen::Vector2d r = pixels[i] - uv;
    cost += r.squaredNorm();
    if (jacobian != nullptr) {
      // r = z - h: d r / d delta = -d h / d delta.
      jacobian->block<2, 6>(2 * i, 0) = d_uv * PointInCameraJacobian(pose_frame_camera, p_camera);
      residual->segment<2>(2 * i) = r;
    }
  }
  return cost;
}

}  // namespace

PoseSolution SolveCameraPose(const CameraIntrinsics& intrinsics,
                             const std::vector<Eigen::Vector3d>& points_frame,
                             const std::vector<Eigen::Vector2d>& pixels_px, double pixel_stddev_px,
                             const std::vector<Pose3>& guesses_frame_camera,
                             const PoseSolverOptions& options,
                             const std::function<bool(const Pose3&)>& admissible) {
  PoseSolution best;
  best.message = "no initial guess";
  if (points_frame.size() < 4 || points_frame.size() != pixels_px.size()) {
    best.message = "need at least 4 point-pixel pairs";
    return best;
  }
  double best_cost = std::numeric_limits<double>::infinity();
  std::vector<std::pair<double, Pose3>> minima;
  for (const Pose3& guess : guesses_frame_camera) {
    Pose3 pose = guess;
    double cost = Reprojection(intrinsics, pose, points_frame, pixels_px, nullptr, nullptr);
    if (!std::isfinite(cost)) continue;
    double lambda = 1e-6;
    int iterations = 0;
    Eigen::MatrixXd j;
    Eigen::VectorXd r;
    for (; iterations < options.max_iterations; ++iterations) {
      Reprojection(intrinsics, pose, points_frame, pixels_px, &j, &r);
      // Gauss-Newton on z - h(pose (+) delta) ~ r - J delta.
      const Matrix6d jtj = j.transpose() * j;
      const Vector6d jtr = j.transpose() * r;
      bool accepted = false;
      Vector6d delta = Vector6d::Zero();
      for (int tries = 0; tries < 20 && !accepted; ++tries) {
        Matrix6d a = jtj;
        a.diagonal() += lambda * (jtj.diagonal().array() + 1e-12).matrix();
        delta = a.ldlt().solve(jtr);
        const Pose3 candidate = RetractCameraPose(pose, delta);
        const double c =
            Reprojection(intrinsics, candidate, points_frame, pixels_px, nullptr, nullptr);
        if (c <= cost) {
          pose = candidate;
          cost = c;
          lambda = std::max(lambda * 0.1, 1e-12);
          accepted = true;
        } else {
          lambda *= 10.0;
        }
      }
      if (!accepted || delta.norm() < options.step_tolerance) break;
    }
    if (admissible && !admissible(pose)) continue;
    minima.emplace_back(cost, pose);
    if (cost < best_cost) {
      best_cost = cost;
      best.pose_frame_camera = pose;
      best.iterations = iterations;
    }
  }
  if (!std::isfinite(best_cost)) {
    best.message = "every initial guess puts points behind the camera or is inadmissible";
    return best;
  }
  // Minima further than 1 cm / 0.5 deg from the solution are distinct.
  best.ambiguity_ratio = std::numeric_limits<double>::infinity();
  for (const auto& [cost, pose] : minima) {
    const Vector6d d = CameraPoseError(best.pose_frame_camera, pose);
    if (d.head<3>().norm() > 0.01 || d.tail<3>().norm() > 0.5 * M_PI / 180) {
      best.ambiguity_ratio = std::min(best.ambiguity_ratio, cost / std::max(best_cost, 1e-300));
    }
  }
  Eigen::MatrixXd j;
  Eigen::VectorXd r;
  Reprojection(intrinsics, best.pose_frame_camera, points_frame, pixels_px, &j, &r);
  const Matrix6d jtj = j.transpose() * j;
  const Eigen::SelfAdjointEigenSolver<Matrix6d> eig(jtj);
  const double max_eig = eig.eigenvalues().maxCoeff();
  if (!(eig.eigenvalues().minCoeff() > options.min_relative_eigenvalue * max_eig)) {
    best.message = "the points do not determine the camera pose (rank-deficient Jacobian)";
    return best;
  }
  best.covariance = pixel_stddev_px * pixel_stddev_px * eig.eigenvectors() *
                    eig.eigenvalues().cwiseInverse().asDiagonal() * eig.eigenvectors().transpose();
  best.rms_px = std::sqrt(best_cost / static_cast<double>(points_frame.size()));
  best.converged = true;
  best.message = "converged";
  return best;
}

std::vector<Pose3> TagPoseGuesses(const CameraIntrinsics& intrinsics,
                                  const std::array<Eigen::Vector2d, 4>& corners_px, double size_m) {
  // DLT of the homography from the tag plane (z = 0) to normalized image
  // coordinates: x ~ H (X, Y, 1); H = lambda [r1 r2 t] (Zhang 2000, Eq. 2).
  const auto object = TargetModel::TagCornersInTag(size_m);
  Eigen::Matrix<double, 8, 9> a;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector2d n = UndistortPixel(intrinsics, corners_px[i]);
    const double x = object[i].x(), y = object[i].y();
    a.row(2 * i) << x, y, 1.0, 0.0, 0.0, 0.0, -n.x() * x, -n.x() * y, -n.x();
    a.row(2 * i + 1) << 0.0, 0.0, 0.0, x, y, 1.0, -n.y() * x, -n.y() * y, -n.y();
  }
  const Eigen::JacobiSVD<Eigen::Matrix<double, 8, 9>> svd(a, Eigen::ComputeFullV);
  const Eigen::Matrix<double, 9, 1> h = svd.matrixV().col(8);
  Eigen::Matrix3d hm;
  hm << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  const double scale = 0.5 * (hm.col(0).norm() + hm.col(1).norm());
  if (!(scale > 0.0) || !std::isfinite(scale)) return {};
  double lambda = 1.0 / scale;
  if (hm(2, 2) * lambda < 0.0) lambda = -lambda;  // the tag in front of the camera
  Eigen::Matrix3d r;
  r.col(0) = lambda * hm.col(0);
  r.col(1) = lambda * hm.col(1);
  r.col(2) = r.col(0).cross(r.col(1));
  const Eigen::JacobiSVD<Eigen::Matrix3d> rsvd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d rotation = rsvd.matrixU() * rsvd.matrixV().transpose();
  if (rotation.determinant() < 0.0) {
    Eigen::Matrix3d u = rsvd.matrixU();
    u.col(2) = -u.col(2);
    rotation = u * rsvd.matrixV().transpose();
  }
  const Eigen::Vector3d t = lambda * hm.col(2);
  if (!rotation.allFinite() || !t.allFinite()) return {};

  Pose3 camera_tag = Pose3::Identity();
  camera_tag.linear() = rotation;
  camera_tag.translation() = t;
  std::vector<Pose3> out = {camera_tag};
  // The mirror solution: the tag normal reflected about the line of sight.
  const Eigen::Vector3d d = t.normalized();
  const Eigen::Vector3d normal = rotation.col(2);
  const Eigen::Vector3d mirrored = 2.0 * normal.dot(d) * d - normal;
  const Eigen::Quaterniond q = Eigen::Quaterniond::FromTwoVectors(normal, mirrored);
  Pose3 mirror = camera_tag;
  mirror.linear() = Orthonormalize(q.toRotationMatrix() * rotation);
  out.push_back(mirror);
  return out;
}

}  // namespace sightline::camnet
