// The simulator: drives a robot along waypoints through a World and produces
// exactly the messages a real robot would (noisy odometry, laser scans ray
// cast in the true map, per-camera target detections), plus the ground truth
// (TRUEPOS, true camera poses), into a RunLog. Deterministic for a seed.
#ifndef SIGHTLINE_FRONTENDS_SIM_SIMULATOR_H_
#define SIGHTLINE_FRONTENDS_SIM_SIMULATOR_H_

#include <string>
#include <vector>

#include "estimation/geometry/error.h"
#include "estimation/geometry/random.h"
#include "frontends/sensors/run_log.h"
#include "frontends/sensors/waypoint.h"
#include "frontends/sensors/world.h"

namespace sightline::sim {

struct SimulatorOptions {
  double max_speed_mps = 0.5;
  double max_turn_rate_radps = 1.0;
  double dt_s = 0.1;  // control step; one ODOM + one TRUEPOS message per step
  double start_time_s = 0.0;
  double waypoint_tolerance_m = 0.02;
  bool simulate_laser = true;
  bool simulate_cameras = true;
  // Validation: returns false and says why for an unusable option.
  bool IsValid(std::string* why) const;
};

// One laser scan of 'world' from the true pose 'pose_map_robot' (odometry
// pose 'pose_odom_robot' recorded in it), with range noise from 'rng':
// what Simulator::SimulateScan takes, for drivers that replay a trajectory.
LaserScan SimulateScanAt(const World& world, const Pose2& pose_map_robot,
                         const Pose2& pose_odom_robot, double time_s, Rng* rng);

class Simulator {
 public:
  // Throws InputError when the world is unusable (empty map, start pose not
  // free) or the options are invalid.
  Simulator(const World& world, const SimulatorOptions& options, uint64_t seed);

  // Drives from the current pose through 'waypoints' (turn toward the next
  // waypoint, then go straight), appending messages to log(). Throws
  // InputError naming the waypoint when a segment leaves free space or comes
  // closer than the robot radius to an obstacle; the messages up to that
  // point stay in the log.
  void DrivePath(const std::vector<Waypoint>& waypoints);
  // One step of DrivePath: to 'waypoint' (then to its yaw, if any); errors
  // name it as waypoint index + 1 of count. A driver that corrects each
  // waypoint by its latest estimate (a path-following controller) calls this.
  void DriveToWaypoint(const Waypoint& waypoint, size_t index = 0, size_t count = 1);

  const Pose2& true_pose() const { return pose_map_robot_; }
  const Pose2& odometry_pose() const { return pose_odom_robot_; }
  double time_s() const { return time_s_; }
  double distance_travelled_m() const { return distance_m_; }
  const World& world() const { return world_; }
  const RunLog& log() const { return log_; }
  RunLog& mutable_log() { return log_; }

  // One sensor reading at the current true pose (used by DrivePath; public so
  // that tests and drivers can probe a pose).
  LaserScan SimulateScan();
  std::vector<TargetDetection> SimulateDetections();
  // Noise-free corners of 'tag' in 'camera' at the current true pose, or
  // false when the tag is not visible (outside the image, out of range, not
  // facing the camera, or occluded by a wall).
  bool VisibleCorners(const CameraSpec& camera, const TargetTag& tag,
                      std::array<Eigen::Vector2d, 4>* corners) const;

 private:
  void Step(double v_mps, double w_radps, double dt_s);
  void EmitSensors();
  void TurnTo(double yaw_rad);
  void DriveTo(const Eigen::Vector2d& position_m);
  // Throws InputError when the robot disc swept from the current position to
  // 'to' leaves free space ('index' is the waypoint's, for the message).
  void CheckSegment(const Eigen::Vector2d& to, size_t index, size_t count) const;

  World world_;
  SimulatorOptions options_;
  Rng rng_;
  // One stream per sensor (forked from rng_; cameras by a hash of their id),
  // so that turning a sensor off or adding a camera does not change the noise
  // any other sensor draws.
  Rng odometry_rng_;
  Rng laser_rng_;
  std::vector<Rng> camera_rngs_;  // parallel to world_.cameras
  // Per camera of world_: the box of undistorted normalized image coordinates
  // the image covers (min x, min y, max x, max y); see VisibleCorners.
  std::vector<Eigen::Vector4d> undistorted_extents_;
  Pose2 pose_map_robot_;
  Pose2 pose_odom_robot_;
  double time_s_ = 0.0;
  int64_t steps_ = 0;  // time_s_ = start_time_s + steps_ * dt_s, free of drift
  double distance_m_ = 0.0;
  double next_scan_s_ = 0.0;
  double next_camera_s_ = 0.0;
  RunLog log_;
};

// The declarations and ground truth a simulated run log starts with: the
// cameras (with their true intrinsics), the target, the true camera poses and
// PARAM lines describing the laser and the noise.
void FillRunLogHeader(const World& world, RunLog* log);

}  // namespace sightline::sim

#endif  // SIGHTLINE_FRONTENDS_SIM_SIMULATOR_H_
