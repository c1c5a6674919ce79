#include "frontends/sensors/run_log.h"

namespace sightline {

const DeclaredCamera* RunLog::FindCamera(const std::string& id) const {
  for (const DeclaredCamera& c : cameras)
    if (c.id == id) return &c;
  return nullptr;
}

const std::string* RunLog::FindParam(const std::string& name) const {
  for (const auto& [k, v] : params)
    if (k == name) return &v;
  return nullptr;
}

void RunLog::Add(const OdometryReading& m) {
  order.push_back({MessageType::kOdometry, odometry.size()});
  odometry.push_back(m);
}
void RunLog::Add(const LaserScan& m) {
  order.push_back({MessageType::kLaser, scans.size()});
  scans.push_back(m);
}
void RunLog::Add(const TargetDetection& m) {
  order.push_back({MessageType::kDetection, detections.size()});
  detections.push_back(m);
}
void RunLog::Add(const CameraImage& m) {
  order.push_back({MessageType::kImage, images.size()});
  images.push_back(m);
}
void RunLog::Add(const TruePose& m) {
  order.push_back({MessageType::kTruePose, true_poses.size()});
  true_poses.push_back(m);
}

void RunLog::AddFrom(const RunLog& other, const MessageRef& ref) {
  switch (ref.type) {
    case MessageType::kOdometry:
      Add(other.odometry[ref.index]);
      break;
    case MessageType::kLaser:
      Add(other.scans[ref.index]);
      break;
    case MessageType::kDetection:
      Add(other.detections[ref.index]);
      break;
    case MessageType::kImage:
      Add(other.images[ref.index]);
      break;
    case MessageType::kTruePose:
      Add(other.true_poses[ref.index]);
      break;
  }
}

RunLog RunLog::WithoutMessages() const {
  RunLog out;
  out.params = params;
  out.cameras = cameras;
  out.target = target;
  out.true_camera_poses = true_camera_poses;
  return out;
}

double RunLog::MessageTime(const MessageRef& ref) const {
  switch (ref.type) {
    case MessageType::kOdometry:
      return odometry[ref.index].time_s;
    case MessageType::kLaser:
      return scans[ref.index].time_s;
    case MessageType::kDetection:
      return detections[ref.index].time_s;
    case MessageType::kImage:
      return images[ref.index].time_s;
    case MessageType::kTruePose:
      return true_poses[ref.index].time_s;
  }
  return 0.0;
}

}  // namespace sightline
