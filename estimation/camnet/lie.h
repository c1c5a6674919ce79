// SO(3) exponential and logarithm and the skew-symmetric matrix, the small
// Lie-group toolkit the camera-network EKF and its pose solver perturb
// rotations with (Rodrigues' formula; Barfoot, "State Estimation for
// Robotics", 2017, Sec. 7.1.3).
#ifndef SIGHTLINE_ESTIMATION_CAMNET_LIE_H_
#define SIGHTLINE_ESTIMATION_CAMNET_LIE_H_

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace sightline::camnet {

// [v]x, so that Skew(a) * b = a.cross(b).
inline Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

// Exp: rotation vector -> rotation matrix.
inline Eigen::Matrix3d ExpSO3(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-12) return Eigen::Matrix3d::Identity() + Skew(w);
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

// Log: rotation matrix -> rotation vector (angle in [0, pi]).
inline Eigen::Vector3d LogSO3(const Eigen::Matrix3d& r) {
  const Eigen::AngleAxisd aa(r);
  return aa.angle() * aa.axis();
}

// Keeps a rotation matrix orthonormal after many small updates.
inline Eigen::Matrix3d Orthonormalize(const Eigen::Matrix3d& r) {
  return Eigen::Quaterniond(r).normalized().toRotationMatrix();
}

}  // namespace sightline::camnet

#endif  // SIGHTLINE_ESTIMATION_CAMNET_LIE_H_
