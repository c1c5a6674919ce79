// The job of `sightline calibrate` (cmd_calibrate.cc) as a function, so that
// `sightline crosscheck` runs the camera-network EKF exactly as calibrate
// does, with the same outputs in its directory.
#ifndef SIGHTLINE_TOOLS_SIGHTLINE_CMD_CALIBRATE_H_
#define SIGHTLINE_TOOLS_SIGHTLINE_CMD_CALIBRATE_H_

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "estimation/geometry/pose3.h"
#include "frontends/io/carmen.h"
#include "frontends/sensors/run_log.h"

namespace sightline::cli {

struct CalibrateArgs {
  std::string log;
  std::string out;
  std::string world;
  double pixel_noise_px = 0.0;  // 0: from the log's PARAMs or the world
  double gate_probability = 0.9999;
  bool intrinsics_from_images = false;
  int max_calibration_views = 40;
  // Motion input other than the log's odometry (see cmd_calibrate.cc).
  std::string trajectory;
  std::vector<double> trajectory_alphas{1e-5, 1e-7, 1e-4, 1e-6};
};

struct CalibrationOutput {
  nlohmann::json report;   // what DIR/report.json holds
  nlohmann::json summary;  // what calibrate prints
};

// Reads the log (malformed lines skipped with warnings), runs the EKF and
// writes args.out/cameras.yaml and args.out/report.json. Throws InputError
// for unusable input.
CalibrationOutput Calibrate(const CalibrateArgs& args);

// The helpers the calibration report and the cross-check share:
// {"position": [x, y, z], "quaternion": [qx, qy, qz, qw]} of a pose, and the
// file line of each of the log's detections (0 when unknown).
nlohmann::json PoseJson(const Pose3& pose);
std::vector<int> DetectionLines(const RunLog& log, const io::CarmenReadReport& read_report);

}  // namespace sightline::cli

#endif  // SIGHTLINE_TOOLS_SIGHTLINE_CMD_CALIBRATE_H_
