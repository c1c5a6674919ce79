// The laser pose-graph back end of an exploration run, shared by `sightline
// explore` (after its loop) and `sightline backend` (offline, on a run saved
// with `explore --save-log`), so the two give the same result from the same
// inputs; and the file of the camera EKF's robot-pose fixes a saved run keeps.
#ifndef SIGHTLINE_TOOLS_SIGHTLINE_BACKEND_H_
#define SIGHTLINE_TOOLS_SIGHTLINE_BACKEND_H_

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "exploration/explorer/explorer.h"
#include "frontends/io/tum.h"
#include "frontends/sensors/run_log.h"
#include "frontends/sensors/world.h"

namespace sightline::cli {

// The back end (estimation/laser_graph) over the filter's keyframes (the
// best particle's trajectory at its updates; the nodes that fall on a scan
// of 'log' are kept) up to the time the robot had travelled 'up_to_m' along
// its true path (infinity: the whole run): re-estimates the trajectory with
// the loop closures the filter missed and re-renders the map from it, then
// runs the camera EKF again over the log (ReplayCameraEkf) with the RBPF's
// pose fixes moved by the back end's correction at their keyframe, so the
// cameras follow the corrected trajectory; without a novel closure that is
// the run's own EKF. Writes map<suffix>.yaml, trajectory<suffix>.tum and
// cameras<suffix>.yaml into 'out'; returns summary.json's laser_graph block.
// 'threads' > 0 caps the back end's threads (0: all cores). With
// 'cameras_in_graph', when the graph has a loop the filter missed, the camera
// detections join it (laser_graph::CameraConstraints, the cameras starting
// from the run's own EKF up to that time) to tell which side of the loop
// drifted; the block then also gives the graph's own camera errors
// (graph_camera_median_error_m).
// (Re-estimating the cameras in batch given this trajectory instead, the
// run-log smoother with it as the motion input, was tried and was worse,
// 0.14 m median against the EKF's 0.035 m on nearest-frontier seed 25: the
// motion chain alone lets the trajectory drift away from the map frame the
// RBPF's absolute fixes hold it in.)
nlohmann::json RunBackEnd(const World& world, const exploration::ExplorerOptions& o,
                          const RunLog& log, const std::vector<io::StampedPose2>& filter_trajectory,
                          const std::vector<exploration::EkfPoseFix>& fixes,
                          const std::filesystem::path& out, const std::string& suffix,
                          double up_to_m, int visits_per_attempt, int threads,
                          bool cameras_in_graph);

// A run directory `sightline backend` can work on, from a run that has just
// ended: run.log.gz (the whole log), ekf_pose_fixes.txt, the best particle's
// trajectory_estimated.tum and a summary.json with what the back end needs
// to know of the run (the world file, the laser range and odometry noise
// scale it ran with, --ekf-motion) plus the strategy, seed and distance.
// `explore --save-log` writes the first three next to its own full summary;
// the strategies report saves each trial this way. Throws InputError when a
// file cannot be written.
void SaveRunForBackEnd(const std::string& dir, const std::string& world_file, const World& world,
                       double odometry_noise_scale, const std::string& strategy, uint64_t seed,
                       double distance_m, const RunLog& log, const exploration::Explorer& explorer);

// RunBackEnd on a saved run directory (above, or `explore --save-log`'s):
// reads DIR/summary.json (the world unless 'world_file' is given, the sensor
// settings), run.log.gz, trajectory_estimated.tum and ekf_pose_fixes.txt, and
// writes the back end's files into 'out' with 'suffix'. Throws InputError
// naming the file for a run that was not saved, cannot be replayed
// (--ekf-motion other than fix) or whose files do not fit together.
// 'run_summary', if given, receives the run's summary.json.
nlohmann::json BackEndOfSavedRun(const std::string& dir, const std::string& world_file,
                                 double up_to_m, int visits_per_attempt, int threads,
                                 const std::filesystem::path& out, const std::string& suffix,
                                 bool cameras_in_graph, nlohmann::json* run_summary = nullptr);

// The world's cameras as 'ekf' estimates them, in the calibrate format
// (unmapped cameras unseen).
void WriteCameras(const World& world, const camnet::CameraNetworkEkf& ekf, const std::string& path);

// ekf_pose_fixes.txt: one fix per line, "time_s odom_x odom_y odom_yaw x y
// yaw c_xx c_xy c_xyaw c_yy c_yyaw c_yawyaw" (the wheel odometry at the fix,
// the RBPF's map-frame pose, the upper triangle of its 3x3 covariance), every
// number written so it reads back to the same double. The reader throws
// InputError naming the file and line for a malformed line, a covariance
// that is not positive definite, or times that go backwards.
void WriteEkfPoseFixes(const std::vector<exploration::EkfPoseFix>& fixes, const std::string& path);
std::vector<exploration::EkfPoseFix> ReadEkfPoseFixes(const std::string& path);

}  // namespace sightline::cli

#endif  // SIGHTLINE_TOOLS_SIGHTLINE_BACKEND_H_
