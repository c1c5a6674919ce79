// The sensor messages every source (a recorded log, the simulator, a robot
// driver) produces and every estimator consumes. Times are seconds (UNIX or
// log-relative, as the source gives them) in doubles named *_s.
#ifndef SIGHTLINE_FRONTENDS_SENSORS_SENSOR_DATA_H_
#define SIGHTLINE_FRONTENDS_SENSORS_SENSOR_DATA_H_

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "estimation/geometry/pose2.h"

namespace sightline {

// Wheel odometry: the robot's pose in the odometry frame (dead reckoning).
struct OdometryReading {
  double time_s = 0.0;
  Pose2 pose_odom_robot;
  double tv_mps = 0.0;    // translational velocity
  double rv_radps = 0.0;  // rotational velocity
  double accel_mps2 = 0.0;
};

// One planar laser scan. Beam i points at angle_min_rad + i * angle_increment_rad
// in the laser frame. A range >= max_range_m means "no return".
struct LaserScan {
  double time_s = 0.0;
  double angle_min_rad = 0.0;
  double angle_increment_rad = 0.0;
  double max_range_m = 0.0;
  double accuracy_m = 0.0;  // ROBOTLASER1's accuracy field, 0 if unknown
  std::vector<double> ranges_m;
  std::vector<double> remissions;  // empty when the source has none
  Pose2 pose_odom_robot;           // the robot's odometry pose at scan time
  Pose2 pose_odom_laser;           // the laser's pose in the odometry frame

  double fov_rad() const {
    return ranges_m.empty() ? 0.0 : angle_increment_rad * (ranges_m.size() - 1);
  }
  double BeamAngle(size_t i) const { return angle_min_rad + angle_increment_rad * i; }
  bool IsMaxRange(size_t i) const { return ranges_m[i] >= max_range_m; }
  // Mounting of the laser on the robot.
  Pose2 pose_robot_laser() const { return Between(pose_odom_robot, pose_odom_laser); }
};

// Four corner pixels of one tag of the robot target, seen by one camera, in
// AprilTag's corner order (see TargetModel::TagCornersInTag).
struct TargetDetection {
  double time_s = 0.0;
  std::string camera_id;
  int tag_id = -1;
  std::array<Eigen::Vector2d, 4> corners_px;
  std::string image_path;  // empty when no image was stored
};

// A camera frame recorded without detections (the detector runs offline).
struct CameraImage {
  double time_s = 0.0;
  std::string camera_id;
  std::string image_path;
};

// Ground truth of a simulated run (CARMEN's TRUEPOS message).
struct TruePose {
  double time_s = 0.0;
  Pose2 pose_map_robot;
  Pose2 pose_odom_robot;
};

}  // namespace sightline

#endif  // SIGHTLINE_FRONTENDS_SENSORS_SENSOR_DATA_H_
