#include "estimation/geometry/pose3.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace sightline {

Eigen::Matrix3d RotationFromRpy(double roll_rad, double pitch_rad, double yaw_rad) {
  return (Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Vector3d RpyFromRotation(const Eigen::Matrix3d& r) {
  // R = Rz(y) Ry(p) Rx(r): r20 = -sin(p).
  const double pitch = std::asin(std::clamp(-r(2, 0), -1.0, 1.0));
  const double roll = std::atan2(r(2, 1), r(2, 2));
  const double yaw = std::atan2(r(1, 0), r(0, 0));
  return {roll, pitch, yaw};
}

Pose3 MakePose3(const Eigen::Vector3d& t, const Eigen::Quaterniond& q) {
  Pose3 p = Pose3::Identity();
  p.linear() = q.normalized().toRotationMatrix();
  p.translation() = t;
  return p;
}

Pose3 Pose3FromPose2(const Pose2& p, double z_m) {
  Pose3 out = Pose3::Identity();
  out.linear() = Eigen::AngleAxisd(p.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  out.translation() = Eigen::Vector3d(p.x, p.y, z_m);
  return out;
}

Pose2 Pose2FromPose3(const Pose3& p) {
  const Eigen::Vector3d x_axis = p.linear().col(0);
  return {p.translation().x(), p.translation().y(), std::atan2(x_axis.y(), x_axis.x())};
}

Pose3 LookAt(const Eigen::Vector3d& position, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - position).normalized();
  // Camera y points down, so x = (-world_z) x z points to the image right.
  Eigen::Vector3d x = Eigen::Vector3d(0, 0, -1).cross(z);
  assert(x.norm() > 1e-9 && "LookAt: vertical viewing direction");
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Pose3 out = Pose3::Identity();
  out.linear().col(0) = x;
  out.linear().col(1) = y;
  out.linear().col(2) = z;
  out.translation() = position;
  return out;
}

double RotationAngleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

bool IsFinite(const Pose3& p) { return p.matrix().allFinite(); }

}  // namespace sightline
