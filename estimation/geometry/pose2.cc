#include "estimation/geometry/pose2.h"

namespace sightline {

double NormalizeAngle(double angle_rad) {
  if (!std::isfinite(angle_rad)) return angle_rad;
  // Angles already in range come back bit-identical (exact file round trips).
  if (angle_rad >= -M_PI && angle_rad < M_PI) return angle_rad;
  double a = std::fmod(angle_rad + M_PI, 2.0 * M_PI);
  if (a < 0.0) a += 2.0 * M_PI;
  return a - M_PI;
}

Eigen::Matrix2d Pose2::rotation() const {
  const double c = std::cos(yaw), s = std::sin(yaw);
  Eigen::Matrix2d r;
  r << c, -s, s, c;
  return r;
}

Pose2 Pose2::operator*(const Pose2& o) const {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return {x + c * o.x - s * o.y, y + s * o.x + c * o.y, yaw + o.yaw};
}

Eigen::Vector2d Pose2::operator*(const Eigen::Vector2d& p) const {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return {x + c * p.x() - s * p.y(), y + s * p.x() + c * p.y()};
}

Pose2 Pose2::Inverse() const {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return {-c * x - s * y, s * x - c * y, -yaw};
}

Pose2 Between(const Pose2& from, const Pose2& to) { return from.Inverse() * to; }

std::ostream& operator<<(std::ostream& os, const Pose2& p) {
  return os << "(" << p.x << ", " << p.y << ", " << p.yaw << ")";
}

}  // namespace sightline
