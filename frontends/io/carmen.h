// CARMEN log files and Sightline run logs (a CARMEN superset).
//
// Standard CARMEN lines (CARMEN logger format; "host" is any word):
//   PARAM name value [ipc_timestamp host logger_timestamp]
//   ODOM x y theta tv rv accel timestamp host logger_timestamp
//   FLASER n r_1..r_n x y theta odom_x odom_y odom_theta timestamp host logger_timestamp
//     (laser pose x y theta, robot odometry pose; FOV from PARAM
//      robot_front_laser_fov [deg] or laser_front_laser_fov, default 180 deg,
//      centred, beams spaced fov/(n-1))
//   ROBOTLASER1 laser_type start_angle fov angular_res max_range accuracy
//     remission_mode n r_1..r_n n_rem rem_1..rem_k laser_x laser_y laser_theta
//     robot_x robot_y robot_theta tv rv forward_safety side_safety turn_axis
//     timestamp host logger_timestamp
//   TRUEPOS true_x true_y true_theta odom_x odom_y odom_theta timestamp host logger_timestamp
// Sightline extensions (each on its own line; CARMEN tools skip unknown types):
//   SL_CAMERA id width height [fx fy cx cy k1 k2 p1 p2 k3]
//   SL_TARGET family n_tags
//   SL_TARGET_TAG tag_id size_m x y z qx qy qz qw        (T_robot_tag)
//   SL_DETECTION camera_id tag_id u0 v0 u1 v1 u2 v2 u3 v3 image timestamp host logger_timestamp
//     (corners in AprilTag order; image is a path relative to the log, or '-')
//   SL_IMAGE camera_id image timestamp host logger_timestamp
//   SL_TRUE_CAMERA camera_id x y z qx qy qz qw           (ground truth T_map_camera)
// Comment lines start with '#'. Other message types are skipped and counted.
#ifndef SIGHTLINE_FRONTENDS_IO_CARMEN_H_
#define SIGHTLINE_FRONTENDS_IO_CARMEN_H_

#include <map>
#include <string>
#include <vector>

#include "frontends/sensors/run_log.h"

namespace sightline::io {

struct CarmenReadOptions {
  // false: the first malformed line throws InputError. true: malformed lines
  // are skipped, each recorded in CarmenReadReport::errors, and reading goes on.
  bool skip_malformed_lines = false;
  // Stop collecting (and throw) after this many malformed lines.
  int max_errors = 1000;
};

struct CarmenReadReport {
  int lines = 0;
  std::map<std::string, int> skipped_types;  // unknown message type -> count
  std::vector<std::string> errors;           // "file:line: problem", when skipping
  std::vector<int> message_lines;            // line of each message, parallel to RunLog::order
};

// Throws InputError (file, line, problem) on malformed input, an empty file
// (no messages at all) or a file that cannot be read. Gzip files are read
// transparently. Detections naming an undeclared camera, or a tag the SL_TARGET
// does not have, are malformed lines.
RunLog ReadCarmenLog(const std::string& path, const CarmenReadOptions& options = {},
                     CarmenReadReport* report = nullptr);

struct CarmenWriteOptions {
  // Laser messages as FLASER (pose fields only, FOV implied) or ROBOTLASER1.
  enum class LaserFormat { kRobotLaser1, kFlaser } laser_format = LaserFormat::kRobotLaser1;
  std::string hostname = "sightline";
};

// Writes messages in RunLog::order, preceded by the PARAM and declaration
// lines. Round trip: ReadCarmenLog(WriteCarmenLog(log)) == log up to the
// printed precision (doubles are written exactly, ranges with 3 decimals).
void WriteCarmenLog(const RunLog& log, const std::string& path,
                    const CarmenWriteOptions& options = {});

}  // namespace sightline::io

#endif  // SIGHTLINE_FRONTENDS_IO_CARMEN_H_
