// Everything a recorded or simulated run holds, in memory: the messages of a
// CARMEN-compatible run log (frontends/io/carmen.h reads and writes it) plus
// the declarations (cameras, target) and the ground truth of simulated runs.
#ifndef SIGHTLINE_FRONTENDS_SENSORS_RUN_LOG_H_
#define SIGHTLINE_FRONTENDS_SENSORS_RUN_LOG_H_

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "frontends/sensors/robot_model.h"
#include "frontends/sensors/sensor_data.h"

namespace sightline {

// A camera declared in a run log. Intrinsics are optional: a real network's
// cameras are uncalibrated until the offline job estimates them.
struct DeclaredCamera {
  std::string id;
  int width = 0;
  int height = 0;
  std::optional<CameraIntrinsics> intrinsics;
};

struct RunLog {
  enum class MessageType { kOdometry, kLaser, kDetection, kImage, kTruePose };
  struct MessageRef {
    MessageType type;
    size_t index;  // into the vector of that type
  };

  std::vector<std::pair<std::string, std::string>> params;  // PARAM name value, in order
  std::vector<OdometryReading> odometry;
  std::vector<LaserScan> scans;
  std::vector<TargetDetection> detections;
  std::vector<CameraImage> images;
  std::vector<TruePose> true_poses;
  std::vector<DeclaredCamera> cameras;
  std::optional<TargetModel> target;
  std::map<std::string, Pose3> true_camera_poses;  // T_map_camera, simulated runs
  std::vector<MessageRef> order;                   // messages in file order

  const DeclaredCamera* FindCamera(const std::string& id) const;
  const std::string* FindParam(const std::string& name) const;

  // Appenders keep 'order' in step with the vectors.
  void Add(const OdometryReading& m);
  void Add(const LaserScan& m);
  void Add(const TargetDetection& m);
  void Add(const CameraImage& m);
  void Add(const TruePose& m);
  // Appends message 'ref' of 'other'.
  void AddFrom(const RunLog& other, const MessageRef& ref);
  // A copy with the declarations, parameters and true camera poses but no
  // messages, to rebuild a log message by message.
  RunLog WithoutMessages() const;
  double MessageTime(const MessageRef& ref) const;
};

}  // namespace sightline

#endif  // SIGHTLINE_FRONTENDS_SENSORS_RUN_LOG_H_
