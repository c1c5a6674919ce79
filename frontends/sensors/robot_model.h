// Descriptions of the sensors: the cameras of the network, the fiducial
// target on the robot, the laser, the odometry noise. Shared by the world
// file, the simulator and the estimators.
#ifndef SIGHTLINE_FRONTENDS_SENSORS_ROBOT_MODEL_H_
#define SIGHTLINE_FRONTENDS_SENSORS_ROBOT_MODEL_H_

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "estimation/geometry/camera_model.h"
#include "estimation/geometry/pose3.h"

namespace sightline {

// One fixed camera of the network.
struct CameraSpec {
  std::string id;
  CameraIntrinsics intrinsics;
  Pose3 pose_map_camera = Pose3::Identity();  // OpenCV camera frame
  double max_detection_range_m = 8.0;
};

// One tag of the robot target. Tag frame as in AprilTag 3 (apriltag_pose.h):
// origin at the tag centre, x right, y down, z into the tag, so the printed
// face looks along -z.
struct TargetTag {
  int id = -1;
  double size_m = 0.0;  // edge of the black square (AprilTag's "tagsize")
  Pose3 pose_robot_tag = Pose3::Identity();
};

struct TargetModel {
  std::string family = "tag36h11";
  std::vector<TargetTag> tags;

  const TargetTag* FindTag(int id) const;
  // The corners in AprilTag's detection order (apriltag_pose.c's object
  // points): (-s/2, s/2), (s/2, s/2), (s/2, -s/2), (-s/2, -s/2) in the tag
  // frame, i.e. bottom-left, bottom-right, top-right, top-left as seen.
  static std::array<Eigen::Vector3d, 4> TagCornersInTag(double size_m);
  std::array<Eigen::Vector3d, 4> TagCornersInRobot(const TargetTag& tag) const;
};

struct LaserSpec {
  int beams = 361;
  double fov_rad = M_PI;
  double max_range_m = 8.0;
  double range_noise_stddev_m = 0.01;
  Pose2 pose_robot_laser;  // mounting
  double rate_hz = 5.0;
  double angle_min_rad() const { return -0.5 * fov_rad; }
  double angle_increment_rad() const { return beams > 1 ? fov_rad / (beams - 1) : 0.0; }
};

// The four noise parameters of the standard odometry motion model
// (Thrun, Burgard, Fox, "Probabilistic Robotics", Sec. 5.4, Table 5.6):
// the rotations have variance alpha1*rot^2 + alpha2*trans^2, the translation
// alpha3*trans^2 + alpha4*(rot1^2 + rot2^2). Angles in rad, distances in m.
// The model is applied to each odometry increment (each ODOM message; the
// simulator's control step, 0.1 s by default). Because the variance grows
// with the square of an increment, the noise accumulated over a distance
// depends on the increment size: a filter that integrates several increments
// at once must either apply the model per message or inflate the alphas.
struct OdometryNoise {
  std::array<double, 4> alphas{0.05, 0.01, 0.05, 0.01};
  bool IsValid() const {
    for (double a : alphas)
      if (!(a >= 0.0) || !std::isfinite(a)) return false;
    return true;
  }
};

}  // namespace sightline

#endif  // SIGHTLINE_FRONTENDS_SENSORS_ROBOT_MODEL_H_
