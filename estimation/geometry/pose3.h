// SE(3) helpers on Eigen::Isometry3d. T_a_b maps points in frame b into a.
#ifndef SIGHTLINE_ESTIMATION_GEOMETRY_POSE3_H_
#define SIGHTLINE_ESTIMATION_GEOMETRY_POSE3_H_

#include <Eigen/Geometry>

#include "estimation/geometry/pose2.h"

namespace sightline {

using Pose3 = Eigen::Isometry3d;

// Roll-pitch-yaw (extrinsic X-Y-Z, i.e. R = Rz(yaw) Ry(pitch) Rx(roll)), rad.
Eigen::Matrix3d RotationFromRpy(double roll_rad, double pitch_rad, double yaw_rad);
Eigen::Vector3d RpyFromRotation(const Eigen::Matrix3d& r);

Pose3 MakePose3(const Eigen::Vector3d& t, const Eigen::Quaterniond& q);
// The planar pose lifted to 3D at height 'z_m' (rotation about +z).
Pose3 Pose3FromPose2(const Pose2& p, double z_m = 0.0);
// Projection onto the plane: x, y and the yaw of the rotated x axis.
Pose2 Pose2FromPose3(const Pose3& p);

// A camera pose in the OpenCV convention (x right, y down, z forward) at
// 'position' looking at 'target', with image "up" as close to world +z as the
// viewing direction allows. Requires target != position and a viewing
// direction that is not vertical.
Pose3 LookAt(const Eigen::Vector3d& position, const Eigen::Vector3d& target);

// Angle of the rotation R_a^T R_b, rad (in [0, pi]).
double RotationAngleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

bool IsFinite(const Pose3& p);

}  // namespace sightline

#endif  // SIGHTLINE_ESTIMATION_GEOMETRY_POSE3_H_
