// Runs the camera-network EKF over a recorded (or simulated) run log, in
// file order: each ODOM message predicts from the previous one, and the
// consecutive SL_DETECTION lines of one camera at one time form one update
// (all tags that camera saw in that frame, stacked).
#ifndef SIGHTLINE_ESTIMATION_CAMNET_RUN_LOG_FILTER_H_
#define SIGHTLINE_ESTIMATION_CAMNET_RUN_LOG_FILTER_H_

#include <functional>
#include <utility>
#include <vector>

#include "estimation/camnet/camera_network_ekf.h"
#include "frontends/sensors/run_log.h"

namespace sightline::camnet {

struct DetectionGroup {
  std::string camera_id;
  double time_s = 0.0;
  std::vector<size_t> detections;  // indices into RunLog::detections
  UpdateReport report;
};

struct RunLogFilterReport {
  int odometry_messages = 0;
  std::vector<DetectionGroup> groups;
};

// The map frame of a run log: its first odometry pose (the simulator's map
// and odometry frames coincide at the start), or the origin.
Pose2 InitialPoseOfRunLog(const RunLog& log);

// The pose at time 't' of time-sorted 'poses': linear in x, y and the
// shortest yaw difference between the neighbouring poses; the first / last
// pose outside their span (then *outside, if given, is set, unless 't' is
// exactly the first time). Throws InputError for no poses.
Pose2 PoseAtTime(const std::vector<std::pair<double, Pose2>>& poses, double t,
                 bool* outside = nullptr);

// The motion input from another source than the log's odometry: a
// trajectory of the same run (e.g. the RBPF's trajectory.tum, centimetre
// accurate where the wheel odometry drifts by metres), as (time, pose)
// pairs in increasing time. Each ODOM message of 'log' gets the trajectory's
// pose at its time stamp (linear interpolation in x, y and the shortest yaw
// difference between the neighbouring poses; held at the first / last pose
// outside the trajectory's span), so the detections keep their alignment
// with the odometry clock. The filter then predicts with the trajectory's
// relative motions; give it that trajectory's own noise model
// (CameraNetworkEkfOptions::odometry_noise, Table 5.6 per ODOM increment).
// Returns how many ODOM messages fell outside the trajectory's span. Throws
// InputError for an empty trajectory or one whose times go backwards.
int ReplaceOdometryWithTrajectory(const std::vector<std::pair<double, Pose2>>& trajectory,
                                  RunLog* log);

// 'on_true_pose', when set, is called at each TRUEPOS message with the filter
// as it is then (for consistency checks against ground truth).
RunLogFilterReport FilterRunLog(
    const RunLog& log, CameraNetworkEkf* ekf,
    const std::function<void(const TruePose&, const CameraNetworkEkf&)>& on_true_pose = nullptr);

}  // namespace sightline::camnet

#endif  // SIGHTLINE_ESTIMATION_CAMNET_RUN_LOG_FILTER_H_
