#include "tools/sightline/backend.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <thread>

#include "estimation/laser_graph/laser_graph.h"
#include "estimation/smoother/run_log_smoother.h"
#include "exploration/explorer/exploration_loop.h"
#include "frontends/io/cameras_yaml.h"
#include "frontends/io/carmen.h"
#include "frontends/io/map_server.h"
#include "frontends/io/text_io.h"
#include "frontends/io/world_file.h"
#include "tools/sightline/explore_setup.h"

namespace sightline::cli {

namespace {

namespace fs = std::filesystem;

// A field of a run's summary.json, or an InputError naming the file.
const nlohmann::json& Field(const nlohmann::json& s, const std::string& file,
                            const std::string& name) {
  if (!s.is_object() || !s.contains(name) || s[name].is_null()) {
    throw InputError(file, 0, "no '" + name + "' (not a summary.json of sightline explore?)");
  }
  return s[name];
}
std::string StringField(const nlohmann::json& s, const std::string& file, const std::string& name) {
  const nlohmann::json& v = Field(s, file, name);
  if (!v.is_string()) throw InputError(file, 0, "'" + name + "' is not a string");
  return v.get<std::string>();
}
double NumberField(const nlohmann::json& s, const std::string& file, const std::string& name) {
  const nlohmann::json& v = Field(s, file, name);
  if (!v.is_number() || !std::isfinite(v.get<double>())) {
    throw InputError(file, 0, "'" + name + "' is not a finite number");
  }
  return v.get<double>();
}

}  // namespace

void WriteCameras(const World& world, const camnet::CameraNetworkEkf& ekf,
                  const std::string& path) {
  std::vector<io::CameraRecord> records;
  for (const CameraSpec& c : world.cameras) {
    io::CameraRecord r;
    r.camera = c;
    r.seen = ekf.IsMapped(c.id);
    if (r.seen) {
      r.camera.pose_map_camera = ekf.camera_pose(c.id);
      r.covariance = ekf.camera_covariance(c.id);
      r.num_detections = ekf.num_detections(c.id);
    }
    records.push_back(r);
  }
  io::WriteCamerasYaml(records, path);
}

nlohmann::json RunBackEnd(const World& world, const exploration::ExplorerOptions& o,
                          const RunLog& log, const std::vector<io::StampedPose2>& filter_trajectory,
                          const std::vector<exploration::EkfPoseFix>& fixes_in,
                          const std::filesystem::path& out, const std::string& suffix,
                          double up_to_m, int visits_per_attempt, int threads,
                          bool cameras_in_graph) {
  // The time the robot reached 'up_to_m' along its true path.
  double until_s = std::numeric_limits<double>::infinity();
  double along = 0.0;
  for (size_t i = 1; i < log.true_poses.size() && std::isfinite(up_to_m); ++i) {
    along += (log.true_poses[i].pose_map_robot.translation() -
              log.true_poses[i - 1].pose_map_robot.translation())
                 .norm();
    if (along >= up_to_m) {
      until_s = log.true_poses[i].time_s;
      break;
    }
  }
  std::vector<laser_graph::Keyframe> keyframes;
  size_t next_scan = 0;
  for (const io::StampedPose2& n : filter_trajectory) {
    if (n.time_s > until_s) break;
    while (next_scan < log.scans.size() && log.scans[next_scan].time_s < n.time_s - 1e-9)
      ++next_scan;
    if (next_scan == log.scans.size()) break;
    if (std::abs(log.scans[next_scan].time_s - n.time_s) > 1e-9) continue;  // not a scan update
    if (!keyframes.empty() && keyframes.back().scan == &log.scans[next_scan]) continue;
    keyframes.push_back({n.time_s, n.pose, &log.scans[next_scan]});
  }
  if (keyframes.empty()) {
    throw InputError(
        "laser graph back end: no keyframe (no pose of the filter's trajectory "
        "falls on a scan of the run log" +
        std::string(std::isfinite(up_to_m) ? " before the given distance" : "") + ")");
  }
  laser_graph::LaserGraphOptions lg;
  lg.matcher = o.rbpf.matcher;
  lg.max_visits_per_attempt = visits_per_attempt;
  lg.slip_motion_alphas = o.rbpf.motion_alphas;
  lg.threads =
      threads > 0 ? threads : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  // The EKF's robot-pose fixes moved by the correction of the keyframe at
  // their update (the map-frame transform taking the filter's keyframe pose
  // to the solution's; a fix without its own keyframe takes the last one's).
  const auto corrected_fixes = [&](const std::vector<Pose2>& solution) {
    std::vector<exploration::EkfPoseFix> fixes = fixes_in;
    size_t k = 0;
    Pose2 correction;  // identity
    for (exploration::EkfPoseFix& f : fixes) {
      while (k < keyframes.size() && keyframes[k].time_s <= f.time_s) {
        correction = solution[k] * keyframes[k].pose_map_robot.Inverse();
        ++k;
      }
      f.pose_map_robot = correction * f.pose_map_robot;
    }
    return fixes;
  };
  const std::vector<camnet::NetworkCamera> network = NetworkCameras(world);
  // Stage 2 of the graph (laser_graph::CameraSource): the cameras as the EKF
  // run again on the stage-1 solution places them, and their frames.
  std::vector<std::string> graph_camera;  // the id of each graph camera
  laser_graph::CameraSource source;
  if (cameras_in_graph) {
    source = [&](const std::vector<Pose2>& solution) {
      const camnet::CameraNetworkEkf ekf =
          exploration::ReplayCameraEkf(o, world.target, network, world.start_pose_map_robot, log,
                                       corrected_fixes(solution), until_s);
      std::vector<laser_graph::CameraStart> starts;
      graph_camera.clear();
      for (size_t c = 0; c < world.cameras.size(); ++c) {
        if (!ekf.IsMapped(world.cameras[c].id)) continue;
        graph_camera.push_back(world.cameras[c].id);
        starts.push_back(
            {world.cameras[c].id, network[c].intrinsics, ekf.camera_pose(world.cameras[c].id)});
      }
      std::vector<laser_graph::Keyframe> at_solution = keyframes;
      for (size_t k = 0; k < at_solution.size(); ++k) at_solution[k].pose_map_robot = solution[k];
      return laser_graph::CameraConstraintsFromLog(
          log, at_solution, world.target, starts, world.odometry_noise, world.pixel_noise_stddev_px,
          world.start_pose_map_robot, until_s);
    };
  }
  const laser_graph::LaserGraphResult g =
      laser_graph::SmoothLaserGraph(keyframes, o.rbpf.grid, lg, source);
  const grid::OccupancyGrid smoothed = laser_graph::RenderMap(keyframes, g.poses, o.rbpf.grid);
  const std::string map_file = (out / ("map" + suffix + ".yaml")).string();
  const std::string trajectory_file = (out / ("trajectory" + suffix + ".tum")).string();
  io::WriteMapServer(smoothed.ToOccupancyMap(), map_file);
  std::vector<io::StampedPose2> traj;
  double max_error = 0.0, max_error_before = 0.0;
  size_t t = 0;
  for (size_t k = 0; k < keyframes.size(); ++k) {
    traj.push_back({keyframes[k].time_s, g.poses[k]});
    while (t + 1 < log.true_poses.size() && log.true_poses[t + 1].time_s <= keyframes[k].time_s)
      ++t;
    if (log.true_poses.empty()) continue;
    const Eigen::Vector2d p = log.true_poses[t].pose_map_robot.translation();
    max_error = std::max(max_error, (g.poses[k].translation() - p).norm());
    max_error_before =
        std::max(max_error_before, (keyframes[k].pose_map_robot.translation() - p).norm());
  }
  io::WriteTumTrajectory2d(traj, trajectory_file);
  const exploration::TruthScorer scorer(world);
  exploration::GroundTruthScore ms;
  scorer.ScoreMap(smoothed, &ms);

  const std::vector<exploration::EkfPoseFix> fixes = corrected_fixes(g.poses);
  const auto replay_start = std::chrono::steady_clock::now();
  const camnet::CameraNetworkEkf ekf = exploration::ReplayCameraEkf(
      o, world.target, network, world.start_pose_map_robot, log, fixes, until_s);
  const double replay_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - replay_start).count();
  exploration::GroundTruthScore cs;
  scorer.ScoreCameras(ekf, &cs);
  const std::string cameras_file = (out / ("cameras" + suffix + ".yaml")).string();
  WriteCameras(world, ekf, cameras_file);

  nlohmann::json block = LaserGraphCounts(g);
  block.update(
      {{"up_to_m", std::isfinite(up_to_m) ? nlohmann::json(up_to_m) : nlohmann::json(nullptr)},
       {"keyframes", keyframes.size()},
       {"visits_per_attempt", lg.max_visits_per_attempt},
       {"map_error", ms.map_error},
       {"explored_fraction", ms.explored_fraction},
       {"max_pose_error_m", max_error},
       {"max_pose_error_before_m", max_error_before},
       {"cameras_mapped", cs.cameras_mapped},
       {"camera_median_error_m", cs.camera_median_error_m},
       {"camera_median_error_deg", cs.camera_median_error_rad * 180.0 / M_PI},
       {"seconds", g.seconds},
       {"cameras_in_graph", cameras_in_graph},
       {"camera_replay_seconds", replay_s},
       {"map", map_file},
       {"trajectory", trajectory_file},
       {"cameras", cameras_file}});
  block["cameras_used"] = g.cameras_used;
  if (g.cameras_used) {
    std::map<std::string, Pose3> graph_cameras;
    for (size_t c = 0; c < graph_camera.size(); ++c)
      graph_cameras[graph_camera[c]] = g.camera_poses[c];
    exploration::GroundTruthScore gs;
    scorer.ScoreCameraPoses(graph_cameras, &gs);
    block.update({{"graph_camera_median_error_m", gs.camera_median_error_m},
                  {"graph_camera_median_error_deg", gs.camera_median_error_rad * 180.0 / M_PI}});
  }
  return block;
}

void SaveRunForBackEnd(const std::string& dir, const std::string& world_file, const World& world,
                       double odometry_noise_scale, const std::string& strategy, uint64_t seed,
                       double distance_m, const RunLog& log,
                       const exploration::Explorer& explorer) {
  io::EnsureDirectory(dir);
  const fs::path out(dir);
  std::vector<io::StampedPose2> estimated;
  if (explorer.rbpf().initialized()) {
    for (const rbpf::TrajectoryNode& n :
         explorer.rbpf().Trajectory(explorer.rbpf().BestParticleIndex())) {
      estimated.push_back({n.time_s, n.pose});
    }
  }
  if (estimated.empty()) throw InputError(dir, 0, "cannot save the run: the RBPF never updated");
  io::WriteTumTrajectory2d(estimated, (out / "trajectory_estimated.tum").string());
  io::WriteCarmenLog(log, (out / "run.log.gz").string());
  WriteEkfPoseFixes(explorer.ekf_pose_fixes(), (out / "ekf_pose_fixes.txt").string());
  const nlohmann::json summary{
      {"world", world_file},
      {"strategy", strategy},
      {"seed", seed},
      {"distance_m", distance_m},
      {"laser_range_m", world.laser.max_range_m},
      {"odometry_noise_scale", odometry_noise_scale},
      {"ekf_motion",
       explorer.options().ekf_motion == exploration::ExplorerOptions::EkfMotion::kRbpfFix
           ? "fix"
           : "other"}};
  io::TextWriter w((out / "summary.json").string());
  w.Write(summary.dump(2) + "\n");
  w.Commit();
}

nlohmann::json BackEndOfSavedRun(const std::string& dir, const std::string& world_file_in,
                                 double up_to_m, int visits_per_attempt, int threads,
                                 const fs::path& out, const std::string& suffix,
                                 bool cameras_in_graph, nlohmann::json* run_summary) {
  const fs::path run(dir);
  const std::string summary_file = (run / "summary.json").string();
  nlohmann::json s;
  try {
    s = nlohmann::json::parse(io::ReadTextFile(summary_file));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(summary_file, 0, std::string("not valid JSON: ") + e.what());
  }
  if (run_summary != nullptr) *run_summary = s;
  std::string world_file = world_file_in;
  if (world_file.empty()) {
    world_file = StringField(s, summary_file, "world");
    if (!fs::exists(world_file)) {
      throw InputError(
          summary_file, 0,
          "the run's world '" + world_file + "' does not exist from here: give --world");
    }
  }
  const std::string ekf_motion = StringField(s, summary_file, "ekf_motion");
  if (ekf_motion != "fix") {
    throw InputError(summary_file, 0,
                     "the run used --ekf-motion " + ekf_motion +
                         ": only runs with --ekf-motion fix (the default) can be replayed");
  }
  const std::string log_file = (run / "run.log.gz").string();
  const std::string fixes_file = (run / "ekf_pose_fixes.txt").string();
  const std::string trajectory_file = (run / "trajectory_estimated.tum").string();
  for (const std::string& f : {log_file, fixes_file}) {
    if (!fs::exists(f)) {
      throw InputError(f, 0, "missing: run `sightline explore` with --save-log to keep it");
    }
  }
  World world = io::ReadWorldFile(world_file);
  exploration::ExplorerOptions o;
  ApplySensorOverrides(NumberField(s, summary_file, "laser_range_m"),
                       NumberField(s, summary_file, "odometry_noise_scale"), &world, &o);
  ConfigureExplorerForWorld(world, &o);
  const RunLog log = io::ReadCarmenLog(log_file);
  if (log.scans.empty()) throw InputError(log_file, 0, "no laser scans");
  const std::vector<io::StampedPose2> trajectory = io::ReadTumTrajectory2d(trajectory_file);
  const std::vector<exploration::EkfPoseFix> fixes = ReadEkfPoseFixes(fixes_file);
  io::EnsureDirectory(out.string());
  try {
    return RunBackEnd(world, o, log, trajectory, fixes, out, suffix, up_to_m, visits_per_attempt,
                      threads, cameras_in_graph);
  } catch (const InputError& e) {
    throw InputError(dir, 0, std::string("the saved run does not fit together: ") + e.what());
  }
}

void WriteEkfPoseFixes(const std::vector<exploration::EkfPoseFix>& fixes, const std::string& path) {
  io::TextWriter w(path);
  w.WriteLine(
      "# Sightline camera-EKF pose fixes (tools/sightline/backend.h): one per RBPF update\n"
      "# time_s odom_x odom_y odom_yaw x y yaw c_xx c_xy c_xyaw c_yy c_yyaw c_yawyaw");
  std::string line;
  for (size_t i = 0; i < fixes.size(); ++i) {
    const exploration::EkfPoseFix& f = fixes[i];
    const Eigen::Matrix3d& c = f.covariance;
    line.clear();
    for (double v : {f.time_s, f.odometry.x, f.odometry.y, f.odometry.yaw, f.pose_map_robot.x,
                     f.pose_map_robot.y, f.pose_map_robot.yaw, c(0, 0), c(0, 1), c(0, 2), c(1, 1),
                     c(1, 2), c(2, 2)}) {
      if (!std::isfinite(v)) {
        throw InputError(path, 0, "cannot write fix " + std::to_string(i) + ": not finite");
      }
      if (!line.empty()) line += ' ';
      line += io::FormatDouble(v);
    }
    w.WriteLine(line);
  }
  w.Commit();
}

std::vector<exploration::EkfPoseFix> ReadEkfPoseFixes(const std::string& path) {
  io::LineReader reader(path);
  std::vector<exploration::EkfPoseFix> fixes;
  std::string line;
  while (reader.Next(&line)) {
    if (io::IsBlankOrComment(line)) continue;
    const std::vector<std::string_view> fields = io::SplitFields(line);
    try {
      io::FieldCursor c(fields, path, reader.line_number(), "pose fix", 0);
      if (fields.size() != 13) {
        c.Fail(
            "expected 13 fields (time_s, odometry x y yaw, pose x y yaw, 6 covariance "
            "entries), found " +
            std::to_string(fields.size()) + (fields.size() < 13 ? " (truncated line?)" : ""));
      }
      exploration::EkfPoseFix f;
      f.time_s = c.Finite("time_s");
      f.odometry.x = c.Finite("odom_x");
      f.odometry.y = c.Finite("odom_y");
      f.odometry.yaw = c.Finite("odom_yaw");
      f.pose_map_robot.x = c.Finite("x");
      f.pose_map_robot.y = c.Finite("y");
      f.pose_map_robot.yaw = c.Finite("yaw");
      Eigen::Matrix3d& m = f.covariance;
      m(0, 0) = c.Finite("c_xx");
      m(0, 1) = m(1, 0) = c.Finite("c_xy");
      m(0, 2) = m(2, 0) = c.Finite("c_xyaw");
      m(1, 1) = c.Finite("c_yy");
      m(1, 2) = m(2, 1) = c.Finite("c_yyaw");
      m(2, 2) = c.Finite("c_yawyaw");
      c.ExpectEnd();
      if (Eigen::LLT<Eigen::Matrix3d>(m).info() != Eigen::Success) {
        c.Fail("the covariance is not positive definite");
      }
      if (!fixes.empty() && f.time_s < fixes.back().time_s) {
        c.Fail("time " + io::FormatDouble(f.time_s) + " s is before the previous fix's " +
               io::FormatDouble(fixes.back().time_s) + " s");
      }
      fixes.push_back(f);
    } catch (const InputError& e) {
      throw reader.WithTruncationNote(e);
    }
  }
  return fixes;
}

}  // namespace sightline::cli
