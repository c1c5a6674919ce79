// sightline simulate: drive the simulated robot along a waypoint path through
// a world and write the run log plus its ground truth.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "frontends/io/cameras_yaml.h"
#include "frontends/io/carmen.h"
#include "frontends/io/path_file.h"
#include "frontends/io/text_io.h"
#include "frontends/io/tum.h"
#include "frontends/io/world_file.h"
#include "frontends/sim/render.h"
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
  // Camera frames as images instead of detections.
  bool images = false;
  int image_every = 1;
  std::string tag_bitmaps = "data/apriltag/tags";
  bool no_intrinsics = false;
};

// "dir/run.log" -> "dir/run" (also strips .gz), for the companion files.
std::string Stem(const std::string& out) {
  std::filesystem::path p(out);
  if (p.extension() == ".gz") p = p.replace_extension();
  return (p.parent_path() / p.stem()).string();
}

struct ImageFrames {
  int frames = 0;    // camera frames with detections
  int rendered = 0;  // of them written as images
  std::string folder;
};

// The run as an image-recording network would log it: every image_every-th
// frame of each camera (the detections of one camera at one time) becomes an
// SL_IMAGE whose PNG is the rendered view of the robot target from the true
// camera at the true robot pose (frontends/sim/render.h); its detections are
// left to the offline job. The other frames are dropped.
RunLog WithImages(const RunLog& log, const World& world, const SimulateArgs& args,
                  const std::string& stem, ImageFrames* frames) {
  const sim::TagBitmaps bitmaps = sim::TagBitmaps::LoadTag36h11(args.tag_bitmaps);
  std::map<double, Pose2> truth;
  for (const TruePose& t : log.true_poses) truth[t.time_s] = t.pose_map_robot;
  const std::filesystem::path folder = stem + ".images";
  io::EnsureDirectory(folder.string());
  frames->folder = folder.string();
  Rng rng(args.seed ^ 0x696d616765ULL);  // the images' own noise stream
  RunLog out = log.WithoutMessages();
  std::map<std::string, int> per_camera;
  const TargetDetection* last = nullptr;
  for (const RunLog::MessageRef& ref : log.order) {
    if (ref.type != RunLog::MessageType::kDetection) {
      out.AddFrom(log, ref);
      continue;
    }
    const TargetDetection& d = log.detections[ref.index];
    const bool same_frame =
        last != nullptr && last->camera_id == d.camera_id && last->time_s == d.time_s;
    last = &d;
    if (same_frame) continue;
    ++frames->frames;
    if (per_camera[d.camera_id]++ % args.image_every != 0) continue;
    const CameraSpec* camera = world.FindCamera(d.camera_id);
    const auto robot = truth.find(d.time_s);
    if (camera == nullptr || robot == truth.end()) {
      throw InputError("simulate --images: detection of '" + d.camera_id + "' at " +
                       io::FormatShort(d.time_s) + " s without its camera or true pose");
    }
    const Pose3 pose_camera_target =
        camera->pose_map_camera.inverse() * Pose3FromPose2(robot->second);
    const cv::Mat image = sim::RenderTargetView(camera->intrinsics, pose_camera_target,
                                                world.target, bitmaps, sim::RenderOptions(), &rng);
    char name[96];
    std::snprintf(name, sizeof(name), "%s_%06d.png", d.camera_id.c_str(),
                  per_camera[d.camera_id] - 1);
    const std::filesystem::path file = folder / name;
    if (!cv::imwrite(file.string(), image)) {
      throw InputError(file.string(), 0, "could not write the image");
    }
    CameraImage frame;
    frame.time_s = d.time_s;
    frame.camera_id = d.camera_id;
    frame.image_path = (folder.filename() / name).string();  // relative to the log
    out.Add(frame);
    ++frames->rendered;
  }
  return out;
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

  const std::filesystem::path out_dir = std::filesystem::path(args.out).parent_path();
  if (!out_dir.empty()) io::EnsureDirectory(out_dir.string());
  const std::string stem = Stem(args.out);
  ImageFrames frames;
  RunLog imaged;
  if (args.images) imaged = WithImages(simulator.log(), world, args, stem, &frames);
  RunLog& log = args.images ? imaged : simulator.mutable_log();
  if (args.no_intrinsics) {
    for (DeclaredCamera& c : log.cameras) c.intrinsics.reset();
  }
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

  std::vector<io::StampedPose2> truth, odom;
  for (const TruePose& t : log.true_poses) {
    truth.push_back({t.time_s, t.pose_map_robot});
    odom.push_back({t.time_s, t.pose_odom_robot});
  }
  io::WriteTumTrajectory2d(truth, stem + ".truth.tum");
  io::WriteTumTrajectory2d(odom, stem + ".odom.tum");
  std::vector<io::CameraRecord> cameras;
  std::map<std::string, int> per_camera;
  for (const TargetDetection& d : simulator.log().detections) ++per_camera[d.camera_id];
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
  summary["detections"] = simulator.log().detections.size();
  if (args.images) {
    summary["image_frames"] = frames.frames;
    summary["images"] = frames.rendered;
    summary["images_folder"] = frames.folder;
  }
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
  sub->add_flag("--images", args->images,
                "log camera frames as rendered images (SL_IMAGE, PNG in STEM.images/) instead of "
                "detections, for the offline job's detector and intrinsic calibration");
  sub->add_option("--image-every", args->image_every,
                  "with --images: keep every N-th frame of each camera (the others are dropped)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--tag-bitmaps", args->tag_bitmaps,
                  "with --images: folder of the tag36h11 bitmaps (tag36_11_NNNNN.png)")
      ->capture_default_str();
  sub->add_flag("--no-intrinsics", args->no_intrinsics,
                "declare the cameras without intrinsics (an uncalibrated network)");
}

}  // namespace sightline::cli
