// Camera calibration files (cameras.yaml): what the offline calibration job
// writes and what the simulator writes as ground truth.
//
//   cameras:
//     - id: cam01
//       status: calibrated            # calibrated | unseen | intrinsics
//       resolution: [640, 480]
//       camera_matrix: [fx, 0, cx, 0, fy, cy, 0, 0, 1]
//       distortion: [k1, k2, p1, p2, k3]
//       T_map_camera:
//         position: [x, y, z]
//         quaternion: [qx, qy, qz, qw]
//       covariance: [36 numbers]      # optional, row-major 6x6 over
//                                     # (position x y z, rotation vector), the
//                                     # rotation perturbation applied on the right
//       detections: 12                # optional
//       max_range: 8.0                # optional
//
// Status 'intrinsics' is a camera whose intrinsics alone were calibrated
// (sightline intrinsics): it has no T_map_camera and no covariance.
#ifndef SIGHTLINE_FRONTENDS_IO_CAMERAS_YAML_H_
#define SIGHTLINE_FRONTENDS_IO_CAMERAS_YAML_H_

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "frontends/sensors/robot_model.h"

namespace sightline::io {

struct CameraRecord {
  CameraSpec camera;
  bool seen = true;  // false: status unseen (pose and covariance meaningless)
  // Status 'intrinsics': calibrated intrinsics, no pose (seen is false).
  bool intrinsics_only = false;
  std::optional<Eigen::Matrix<double, 6, 6>> covariance;
  int num_detections = 0;
};

// Throws InputError (file:line: problem) on missing keys, bad numbers, a
// camera matrix with non-zero skew or a bottom row other than 0 0 1, a
// quaternion far from unit norm, a covariance that is not symmetric positive
// semi-definite, or duplicate ids.
std::vector<CameraRecord> ReadCamerasYaml(const std::string& path);
void WriteCamerasYaml(const std::vector<CameraRecord>& cameras, const std::string& path);

}  // namespace sightline::io

#endif  // SIGHTLINE_FRONTENDS_IO_CAMERAS_YAML_H_
