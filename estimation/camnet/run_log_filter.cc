#include "estimation/camnet/run_log_filter.h"

#include <algorithm>

#include "estimation/geometry/error.h"

namespace sightline::camnet {

Pose2 InitialPoseOfRunLog(const RunLog& log) {
  return log.odometry.empty() ? Pose2() : log.odometry.front().pose_odom_robot;
}

Pose2 PoseAtTime(const std::vector<std::pair<double, Pose2>>& poses, double t, bool* outside) {
  if (poses.empty()) throw InputError("trajectory: no poses");
  const auto after = std::lower_bound(
      poses.begin(), poses.end(), t,
      [](const std::pair<double, Pose2>& p, double time) { return p.first < time; });
  if (after == poses.begin() || after == poses.end()) {
    const bool exact = after != poses.end() && after->first == t;
    if (outside != nullptr) *outside = !exact;
    return after == poses.end() ? poses.back().second : poses.front().second;
  }
  if (outside != nullptr) *outside = false;
  const auto& [t1, p1] = *after;
  const auto& [t0, p0] = *(after - 1);
  const double f = t1 > t0 ? (t - t0) / (t1 - t0) : 1.0;
  return Pose2(p0.x + f * (p1.x - p0.x), p0.y + f * (p1.y - p0.y),
               NormalizeAngle(p0.yaw + f * NormalizeAngle(p1.yaw - p0.yaw)));
}

int ReplaceOdometryWithTrajectory(const std::vector<std::pair<double, Pose2>>& trajectory,
                                  RunLog* log) {
  if (trajectory.empty()) throw InputError("trajectory: no poses");
  for (size_t i = 1; i < trajectory.size(); ++i) {
    if (trajectory[i].first < trajectory[i - 1].first) {
      throw InputError("trajectory: time goes backwards at pose " + std::to_string(i + 1));
    }
  }
  int outside = 0;
  for (OdometryReading& odom : log->odometry) {
    bool out = false;
    odom.pose_odom_robot = PoseAtTime(trajectory, odom.time_s, &out);
    outside += out ? 1 : 0;
  }
  return outside;
}

RunLogFilterReport FilterRunLog(
    const RunLog& log, CameraNetworkEkf* ekf,
    const std::function<void(const TruePose&, const CameraNetworkEkf&)>& on_true_pose) {
  RunLogFilterReport report;
  bool have_odometry = false;
  Pose2 last_odometry;
  DetectionGroup group;
  std::vector<TagObservation> tags;
  const auto flush = [&]() {
    if (group.detections.empty()) return;
    group.report = ekf->Update(group.camera_id, tags);
    report.groups.push_back(std::move(group));
    group = DetectionGroup();
    tags.clear();
  };
  for (const RunLog::MessageRef& ref : log.order) {
    if (ref.type != RunLog::MessageType::kDetection) flush();
    switch (ref.type) {
      case RunLog::MessageType::kOdometry: {
        const Pose2& pose = log.odometry[ref.index].pose_odom_robot;
        if (have_odometry) ekf->Predict(last_odometry, pose);
        last_odometry = pose;
        have_odometry = true;
        ++report.odometry_messages;
        break;
      }
      case RunLog::MessageType::kDetection: {
        const TargetDetection& d = log.detections[ref.index];
        if (!group.detections.empty() &&
            (d.camera_id != group.camera_id || d.time_s != group.time_s)) {
          flush();
        }
        group.camera_id = d.camera_id;
        group.time_s = d.time_s;
        group.detections.push_back(ref.index);
        tags.push_back({d.tag_id, d.corners_px});
        break;
      }
      case RunLog::MessageType::kTruePose:
        if (on_true_pose) on_true_pose(log.true_poses[ref.index], *ekf);
        break;
      case RunLog::MessageType::kLaser:
      case RunLog::MessageType::kImage:
        break;
    }
  }
  flush();
  return report;
}

}  // namespace sightline::camnet
