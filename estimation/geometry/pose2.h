// SE(2) poses. A Pose2 named pose_a_b maps points in frame b into frame a
// (DESIGN.md conventions): p_a = pose_a_b * p_b.
#ifndef SIGHTLINE_ESTIMATION_GEOMETRY_POSE2_H_
#define SIGHTLINE_ESTIMATION_GEOMETRY_POSE2_H_

#include <Eigen/Core>
#include <cmath>
#include <ostream>

namespace sightline {

// Wraps an angle into [-pi, pi).
double NormalizeAngle(double angle_rad);

struct Pose2 {
  double x = 0.0;    // m
  double y = 0.0;    // m
  double yaw = 0.0;  // rad, kept in [-pi, pi) by the operations below

  Pose2() = default;
  Pose2(double x_m, double y_m, double yaw_rad) : x(x_m), y(y_m), yaw(NormalizeAngle(yaw_rad)) {}

  Eigen::Vector2d translation() const { return {x, y}; }
  Eigen::Matrix2d rotation() const;
  Eigen::Vector3d vector() const { return {x, y, yaw}; }
  static Pose2 FromVector(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

  Pose2 operator*(const Pose2& other) const;
  Eigen::Vector2d operator*(const Eigen::Vector2d& p) const;
  Pose2 Inverse() const;
  bool IsFinite() const { return std::isfinite(x) && std::isfinite(y) && std::isfinite(yaw); }
};

// The motion from 'from' to 'to' expressed in the frame of 'from':
// from.Inverse() * to (the "ominus" of Lu & Milios 1997).
Pose2 Between(const Pose2& from, const Pose2& to);

std::ostream& operator<<(std::ostream& os, const Pose2& p);

}  // namespace sightline

#endif  // SIGHTLINE_ESTIMATION_GEOMETRY_POSE2_H_
