// sightline simulate: drive the simulated robot along a waypoint path through
// a world and write the run log plus its ground truth.
#include <filesystem>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>

#include "frontends/io/cameras_yaml.h"
#include "frontends/io/carmen.h"
#include "frontends/io/path_file.h"
#include "frontends/io/text_io.h"
#include "frontends/io/tum.h"
#include "frontends/io/world_file.h"
#include "frontends/sim/simulator.h"
#include "tools/sightline/command.h"

namespace sightline::cli {

namespace {

struct SimulateArgs {
  std::string world;
  std::string path;
  uint64_t seed = 1;
  std::string out;
  std::string laser_format = "robotlaser1";
  bool no_laser = false;
  bool no_cameras = false;
  double speed_mps = 0.5;
};

// "dir/run.log" -> "dir/run" (also strips .gz), for the companion files.
std::string Stem(const std::string& out) {
  std::filesystem::path p(out);
  if (p.extension() == ".gz") p = p.replace_extension();
  return (p.parent_path() / p.stem()).string();
}

int RunSimulate(const SimulateArgs& args) {
  const World world = io::ReadWorldFile(args.world);
  const std::vector<Waypoint> waypoints = io::ReadPathFile(args.path);

  sim::SimulatorOptions options;
  options.max_speed_mps = args.speed_mps;
  options.simulate_laser = !args.no_laser;
  options.simulate_cameras = !args.no_cameras;
  std::string why;
  if (!options.IsValid(&why)) throw InputError("--speed: " + why);
  sim::Simulator simulator(world, options, args.seed);

  // The simulator names the failing waypoint ("waypoint k of n"); what was
  // driven before it stays in the log and is written below.
  std::string failure;
  try {
    simulator.DrivePath(waypoints);
  } catch (const InputError& e) {
    failure = args.path + ": " + e.what();
  }

  const RunLog& log = simulator.log();
  const std::filesystem::path out_dir = std::filesystem::path(args.out).parent_path();
  if (!out_dir.empty()) io::EnsureDirectory(out_dir.string());
  io::CarmenWriteOptions write_options;
  if (args.laser_format == "flaser") {
    // FLASER has no accuracy field: the scans go out without it.
    write_options.laser_format = io::CarmenWriteOptions::LaserFormat::kFlaser;
    RunLog flaser_log = log;
    for (LaserScan& s : flaser_log.scans) s.accuracy_m = 0.0;
    io::WriteCarmenLog(flaser_log, args.out, write_options);
  } else {
    io::WriteCarmenLog(log, args.out, write_options);
  }

  const std::string stem = Stem(args.out);
  std::vector<io::StampedPose2> truth, odom;
  for (const TruePose& t : log.true_poses) {
    truth.push_back({t.time_s, t.pose_map_robot});
    odom.push_back({t.time_s, t.pose_odom_robot});
  }
  io::WriteTumTrajectory2d(truth, stem + ".truth.tum");
  io::WriteTumTrajectory2d(odom, stem + ".odom.tum");
  std::vector<io::CameraRecord> cameras;
  std::map<std::string, int> per_camera;
  for (const TargetDetection& d : log.detections) ++per_camera[d.camera_id];
  for (const CameraSpec& c : world.cameras) {
    io::CameraRecord r;
    r.camera = c;
    r.num_detections = per_camera[c.id];
    cameras.push_back(r);
  }
  io::WriteCamerasYaml(cameras, stem + ".cameras_true.yaml");

  nlohmann::json summary;
  summary["world"] = world.name;
  summary["seed"] = args.seed;
  summary["waypoints"] = waypoints.size();
  summary["duration_s"] = simulator.time_s() - options.start_time_s;
  summary["distance_m"] = simulator.distance_travelled_m();
  summary["odometry_messages"] = log.odometry.size();
  summary["scans"] = log.scans.size();
  summary["detections"] = log.detections.size();
  nlohmann::json seen = nlohmann::json::object();
  for (const auto& [id, n] : per_camera) seen[id] = n;
  summary["detections_per_camera"] = seen;
  summary["cameras_seen"] = per_camera.size();
  summary["cameras_total"] = world.cameras.size();
  summary["files"] = {{"run_log", args.out},
                      {"true_trajectory", stem + ".truth.tum"},
                      {"odometry_trajectory", stem + ".odom.tum"},
                      {"true_cameras", stem + ".cameras_true.yaml"}};
  if (!failure.empty()) summary["error"] = failure;
  std::cout << summary.dump(2) << std::endl;
  if (!failure.empty()) {
    std::cerr << "sightline: error: " << failure << "\n"
              << "sightline: the run up to that waypoint was written to " << args.out << "\n";
    return kExitInputError;
  }
  return kExitOk;
}

}  // namespace

void AddSimulateCommand(CLI::App* app, CommandRunner* selected) {
  auto args = std::make_shared<SimulateArgs>();
  CLI::App* sub = AddCommand(
      app, "simulate",
      "Drive the simulated robot along a waypoint path and write a run log with ground truth",
      selected, [args]() { return RunSimulate(*args); });
  sub->add_option("--world", args->world, "world file (YAML)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--path", args->path, "waypoint file: 'x y [yaw_deg]' per line")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--seed", args->seed, "random seed (same seed, same run)")->capture_default_str();
  sub->add_option("--out", args->out,
                  "run log to write (CARMEN text, .gz to compress); ground truth goes next to "
                  "it as STEM.truth.tum, STEM.odom.tum and STEM.cameras_true.yaml")
      ->required();
  sub->add_option("--laser-format", args->laser_format,
                  "robotlaser1 or flaser (FLASER drops the accuracy field)")
      ->check(CLI::IsMember({"robotlaser1", "flaser"}))
      ->capture_default_str();
  sub->add_option("--speed", args->speed_mps, "maximum speed, m/s")->capture_default_str();
  sub->add_flag("--no-laser", args->no_laser, "do not simulate the laser");
  sub->add_flag("--no-cameras", args->no_cameras, "do not simulate camera detections");
}

}  // namespace sightline::cli
