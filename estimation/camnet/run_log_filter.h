// Runs the camera-network EKF over a recorded (or simulated) run log, in
// file order: each ODOM message predicts from the previous one, and the
// consecutive SL_DETECTION lines of one camera at one time form one update
// (all tags that camera saw in that frame, stacked).
#ifndef SIGHTLINE_ESTIMATION_CAMNET_RUN_LOG_FILTER_H_
#define SIGHTLINE_ESTIMATION_CAMNET_RUN_LOG_FILTER_H_

#include <functional>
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

// 'on_true_pose', when set, is called at each TRUEPOS message with the filter
// as it is then (for consistency checks against ground truth).
RunLogFilterReport FilterRunLog(
    const RunLog& log, CameraNetworkEkf* ekf,
    const std::function<void(const TruePose&, const CameraNetworkEkf&)>& on_true_pose = nullptr);

}  // namespace sightline::camnet

#endif  // SIGHTLINE_ESTIMATION_CAMNET_RUN_LOG_FILTER_H_
