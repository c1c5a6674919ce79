// sightline calibrate: offline camera-network calibration from a run log.
// Runs the camera-network EKF (estimation/camnet) over the log's odometry and
// tag detections and writes DIR/cameras.yaml (every camera with intrinsics:
// the calibrated ones with T_map_camera, its 6x6 covariance and the number of
// detections used; the others as 'unseen') and DIR/report.json (per-camera
// errors against the log's ground truth when it has SL_TRUE_CAMERA lines,
// NEES, the uncertainty of the camera map and of the robot, and every warning
// with file:line).
//
// Bad input does not stop the job: a malformed line (including a detection
// naming an undeclared camera or tag), a corner outside the image, a
// degenerate corner set, a detection outside the innovation gate: each is
// skipped with a counted warning and the rest of the log is used.
//
// Motion input: the log's ODOM messages with the odometry noise of the log's
// PARAMs or the world, or, with --trajectory TUM, the relative motions of
// that trajectory of the same run (the laser SLAM's trajectory.tum is
// centimetre-accurate where wheel odometry drifts by metres, and the
// cameras' absolute accuracy can be no better than the robot's): its poses
// are interpolated to the ODOM time stamps (so the detections stay aligned
// with the motion) and predicted with the odometry model of --trajectory-alphas
// (Table 5.6 per ODOM increment; the default, 1e-5 1e-7 1e-4 1e-6, is a
// translation sigma of 1 % of each increment and rotation sigmas of 0.18 deg
// per rad turned and 0.018 deg per metre driven, the size of random walk the
// accuracy test of tests/estimation/camnet/consistency_test.cc simulates).
//
// Images: every SL_IMAGE frame goes through the AprilTag detector
// (frontends/calibration/run_log_images.h) and its target-tag detections take
// its place in the log; unreadable frames and frames without target tags are
// counted warnings (frames without target tags are only counted).
// Intrinsics come from the log's SL_CAMERA lines, else from --world, else
// from the camera's images: every detection, placed by the robot's pose
// (odometry or --trajectory) at its time, in one fit
// (CalibrateIntrinsicsFromPosedViews in frontends/calibration/intrinsics.h).
// With --intrinsics-from-images the images are used for every camera that
// has them. Cameras without intrinsics are reported as 'no_intrinsics'.
#include "tools/sightline/cmd_calibrate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>

#include "estimation/camnet/camera_network_ekf.h"
#include "estimation/camnet/chi_square.h"
#include "estimation/camnet/run_log_filter.h"
#include "estimation/geometry/statistics.h"
#include "frontends/calibration/intrinsics.h"
#include "frontends/calibration/run_log_images.h"
#include "frontends/io/cameras_yaml.h"
#include "frontends/io/carmen.h"
#include "frontends/io/text_io.h"
#include "frontends/io/tum.h"
#include "frontends/io/world_file.h"
#include "tools/sightline/command.h"

namespace sightline::cli {

namespace {

constexpr double kRadToDeg = 180.0 / M_PI;
// Warnings listed one by one in the report (all are counted).
constexpr size_t kMaxListedWarnings = 1000;

class Warnings {
 public:
  void Add(const std::string& kind, const std::string& where, const std::string& message) {
    ++counts_[kind];
    ++total_;
    if (list_.size() < kMaxListedWarnings) {
      list_.push_back({{"kind", kind}, {"where", where}, {"message", message}});
    }
  }
  int total() const { return total_; }
  nlohmann::json ToJson() const {
    nlohmann::json by_kind = nlohmann::json::object();
    for (const auto& [kind, n] : counts_) by_kind[kind] = n;
    return {{"count", total_},
            {"by_kind", by_kind},
            {"listed", list_.size()},
            {"list", list_.empty() ? nlohmann::json::array() : nlohmann::json(list_)}};
  }

 private:
  std::map<std::string, int> counts_;
  std::vector<nlohmann::json> list_;
  int total_ = 0;
};

// A malformed line as the reader words it (carmen.cc).
std::string MalformedKind(const std::string& error) {
  if (error.find("SL_DETECTION") != std::string::npos) {
    if (error.find("is not declared by an earlier SL_CAMERA") != std::string::npos) {
      return "unknown_camera";
    }
    if (error.find("is not declared by the SL_TARGET_TAG") != std::string::npos) {
      return "unknown_tag";
    }
  }
  return "malformed_line";
}

std::optional<double> NumericParam(const RunLog& log, const std::string& name) {
  const std::string* value = log.FindParam(name);
  double v = 0.0;
  if (value == nullptr || !io::ParseDouble(*value, &v) || !std::isfinite(v)) return std::nullopt;
  return v;
}

nlohmann::json UncertaintyJson(const camnet::Uncertainty& u) {
  return {
      {"dim", u.dim}, {"trace", u.trace}, {"log_det", u.log_det}, {"entropy_nats", u.entropy_nats}};
}

}  // namespace

nlohmann::json PoseJson(const Pose3& pose) {
  const std::array<double, 7> f = io::TranslationQuaternionFields(pose);
  return {{"position", {f[0], f[1], f[2]}}, {"quaternion", {f[3], f[4], f[5], f[6]}}};
}

std::vector<int> DetectionLines(const RunLog& log, const io::CarmenReadReport& read_report) {
  std::vector<int> lines(log.detections.size(), 0);
  for (size_t i = 0; i < log.order.size() && i < read_report.message_lines.size(); ++i) {
    if (log.order[i].type == RunLog::MessageType::kDetection) {
      lines[log.order[i].index] = read_report.message_lines[i];
    }
  }
  return lines;
}

namespace {

// The detections of 'camera' that came from images, one view per frame,
// placed at the odometry pose of their time (linear between ODOM messages).
std::vector<calibration::PosedTargetView> PosedViews(const RunLog& log, const std::string& camera) {
  std::vector<calibration::PosedTargetView> views;
  if (log.odometry.empty()) return views;
  // The odometry (after --trajectory: the trajectory's) poses by time.
  std::vector<std::pair<double, Pose2>> odometry;
  for (const OdometryReading& o : log.odometry) odometry.emplace_back(o.time_s, o.pose_odom_robot);
  double last_time = -1.0;
  for (const TargetDetection& d : log.detections) {
    if (d.camera_id != camera || d.image_path.empty()) continue;
    if (views.empty() || d.time_s != last_time) {
      views.push_back({camnet::PoseAtTime(odometry, d.time_s), {}});
      last_time = d.time_s;
    }
    views.back().tags.emplace_back(d.tag_id, d.corners_px);
  }
  return views;
}

}  // namespace

CalibrationOutput Calibrate(const CalibrateArgs& args) {
  const auto start = std::chrono::steady_clock::now();
  Warnings warnings;

  io::CarmenReadOptions read_options;
  read_options.skip_malformed_lines = true;
  io::CarmenReadReport read_report;
  RunLog log = io::ReadCarmenLog(args.log, read_options, &read_report);
  for (const std::string& e : read_report.errors) {
    // "file:line: problem": the place is the message's prefix.
    const size_t colon = e.find(": ");
    warnings.Add(MalformedKind(e), colon == std::string::npos ? args.log : e.substr(0, colon),
                 colon == std::string::npos ? e : e.substr(colon + 2));
  }
  std::optional<World> world;
  if (!args.world.empty()) world = io::ReadWorldFile(args.world);

  // The target, needed to detect it in images.
  TargetModel target;
  if (log.target.has_value()) {
    target = *log.target;
  } else if (world.has_value()) {
    target = world->target;
  } else {
    throw InputError(args.log, 0,
                     "no SL_TARGET declares the robot target (give the world with --world)");
  }
  const auto message_line = [&](size_t message) {
    return message < read_report.message_lines.size() ? read_report.message_lines[message] : 0;
  };

  // Images: detections in place of the frames, views for the intrinsics.
  calibration::ImageDetectionReport images;
  const size_t logged_images = log.images.size();
  if (!log.images.empty()) {
    apriltag::DetectorOptions detector;
    detector.family = target.family;
    RunLog detected = calibration::DetectTargetInImages(log, args.log, target, detector, &images);
    std::vector<size_t> image_message(log.images.size(), 0);
    for (size_t m = 0; m < log.order.size(); ++m) {
      if (log.order[m].type == RunLog::MessageType::kImage) image_message[log.order[m].index] = m;
    }
    for (const calibration::ImageProblem& p : images.problems) {
      if (p.kind == "no_target_tags") continue;  // counted, normal when the robot is half out
      warnings.Add(p.kind, args.log + ":" + std::to_string(message_line(image_message[p.image])),
                   p.message);
    }
    // The file lines of the new log's messages (an image's detections: the image's line).
    std::vector<int> lines;
    for (const size_t source : images.source_message) lines.push_back(message_line(source));
    read_report.message_lines = std::move(lines);
    log = std::move(detected);
  }

  // Where each message is in the file, for the warnings.
  const std::vector<int> detection_line = DetectionLines(log, read_report);
  const auto where = [&](size_t detection) {
    return args.log + ":" + std::to_string(detection_line[detection]);
  };

  // Noise models: the command line, the simulator's PARAMs, the world, defaults.
  camnet::CameraNetworkEkfOptions options;
  options.gate_probability = args.gate_probability;
  std::string pixel_source = "default", odometry_source = "default";
  if (args.pixel_noise_px > 0.0) {
    options.pixel_noise_stddev_px = args.pixel_noise_px;
    pixel_source = "command line";
  } else if (const auto v = NumericParam(log, "sim_pixel_noise_px"); v && *v > 0.0) {
    options.pixel_noise_stddev_px = *v;
    pixel_source = "log PARAM sim_pixel_noise_px";
  } else if (world.has_value()) {
    options.pixel_noise_stddev_px = world->pixel_noise_stddev_px;
    pixel_source = "world";
  } else {
    warnings.Add("assumed_noise", args.log,
                 "pixel noise not given (--pixel-noise, PARAM sim_pixel_noise_px or --world); "
                 "assuming " +
                     io::FormatShort(options.pixel_noise_stddev_px) + " px");
  }
  std::array<std::optional<double>, 4> alphas;
  bool all_alphas = true;
  for (size_t i = 0; i < 4; ++i) {
    alphas[i] = NumericParam(log, "sim_odometry_alpha" + std::to_string(i + 1));
    all_alphas = all_alphas && alphas[i].has_value() && *alphas[i] >= 0.0;
  }
  if (all_alphas) {
    for (size_t i = 0; i < 4; ++i) options.odometry_noise.alphas[i] = *alphas[i];
    odometry_source = "log PARAM sim_odometry_alpha1..4";
  } else if (world.has_value()) {
    options.odometry_noise = world->odometry_noise;
    odometry_source = "world";
  } else {
    warnings.Add("assumed_noise", args.log,
                 "odometry noise not given (PARAM sim_odometry_alpha1..4 or --world); assuming "
                 "the default alphas");
  }
  std::string motion_source = "odometry";
  if (!args.trajectory.empty()) {
    // The trajectory's relative motions replace the odometry's, with the
    // trajectory's own noise model.
    std::vector<std::pair<double, Pose2>> trajectory;
    for (const io::StampedPose2& p : io::ReadTumTrajectory2d(args.trajectory)) {
      trajectory.emplace_back(p.time_s, p.pose);
    }
    const int outside = camnet::ReplaceOdometryWithTrajectory(trajectory, &log);
    if (outside > 0) {
      warnings.Add("outside_trajectory", args.trajectory,
                   std::to_string(outside) +
                       " ODOM messages lie outside the trajectory's time span; the robot is held "
                       "at the trajectory's first / last pose there");
    }
    for (size_t i = 0; i < 4; ++i) options.odometry_noise.alphas[i] = args.trajectory_alphas[i];
    odometry_source = "--trajectory-alphas";
    motion_source = "trajectory " + args.trajectory;
  }
  // The cameras and their intrinsics.
  std::vector<camnet::NetworkCamera> network;
  std::map<std::string, std::string> intrinsics_source;
  std::map<std::string, nlohmann::json> intrinsics_json;
  // Intrinsics from a camera's images; false (with a warning) when there are
  // none or the calibration fails.
  const auto from_images = [&](const DeclaredCamera& c, CameraIntrinsics* k) {
    const auto views = images.views.find(c.id);
    if (views == images.views.end()) return false;
    std::vector<std::string> paths;
    const size_t n = views->second.size(), used = std::min<size_t>(n, args.max_calibration_views);
    for (size_t i = 0; i < used; ++i) paths.push_back(views->second[i * n / used]);
    calibration::IntrinsicsOptions board_options;
    board_options.detector.family = target.family;
    // A target a few hundred pixels across pins k3 down poorly.
    board_options.fix_k3 = true;
    try {
      // The posed-view fit starts from several focal lengths by itself; it
      // needs the image size, which SL_CAMERA declares. A log that does not
      // gets it (and one more start) from a calibration of the views one
      // by one.
      CameraIntrinsics initial;
      initial.width = c.width;
      initial.height = c.height;
      if (c.width <= 0 || c.height <= 0) {
        initial = calibration::CalibrateIntrinsicsFromFiles(
                      paths, calibration::TagTargetBoard(target), board_options)
                      .camera;
      } else {
        initial.fx = initial.fy = c.width;
        initial.cx = 0.5 * c.width - 0.5;
        initial.cy = 0.5 * c.height - 0.5;
      }
      const std::vector<calibration::PosedTargetView> posed = PosedViews(log, c.id);
      const calibration::IntrinsicsResult result = calibration::CalibrateIntrinsicsFromPosedViews(
          posed, target, initial.width, initial.height, initial);
      *k = result.camera;
      nlohmann::json j{{"rms_px", result.rms_px},
                       {"method", "posed views (robot motion)"},
                       {"views_used", result.views_used},
                       {"views_rejected", result.views_rejected},
                       {"points", result.points},
                       {"images_with_target", n},
                       {"camera_matrix", {k->fx, k->fy, k->cx, k->cy}},
                       {"distortion", k->distortion}};
      const CameraSpec* spec = world.has_value() ? world->FindCamera(c.id) : nullptr;
      if (spec != nullptr) {
        const CameraIntrinsics& t = spec->intrinsics;
        j["vs_world"] = {{"fx_rel_error", k->fx / t.fx - 1.0},
                         {"fy_rel_error", k->fy / t.fy - 1.0},
                         {"cx_error_px", k->cx - t.cx},
                         {"cy_error_px", k->cy - t.cy}};
      }
      intrinsics_json[c.id] = j;
      return true;
    } catch (const InputError& e) {
      warnings.Add("intrinsics_failed", args.log,
                   "camera '" + c.id + "': intrinsic calibration from " +
                       std::to_string(paths.size()) + " images failed: " + e.what());
      return false;
    }
  };
  for (const DeclaredCamera& c : log.cameras) {
    const CameraSpec* spec = world.has_value() ? world->FindCamera(c.id) : nullptr;
    camnet::NetworkCamera camera;
    camera.id = c.id;
    if (spec != nullptr) camera.max_detection_range_m = spec->max_detection_range_m;
    if (args.intrinsics_from_images && images.views.count(c.id) > 0 &&
        from_images(c, &camera.intrinsics)) {
      intrinsics_source[c.id] = "images";
    } else if (c.intrinsics.has_value()) {
      camera.intrinsics = *c.intrinsics;
      camera.intrinsics.width = c.width;
      camera.intrinsics.height = c.height;
      intrinsics_source[c.id] = "log";
    } else if (spec != nullptr) {
      camera.intrinsics = spec->intrinsics;
      intrinsics_source[c.id] = "world";
    } else if (!args.intrinsics_from_images && from_images(c, &camera.intrinsics)) {
      intrinsics_source[c.id] = "images";
    } else {
      intrinsics_source[c.id] = "none";
      warnings.Add("no_intrinsics", args.log,
                   "camera '" + c.id +
                       "' has no intrinsics (SL_CAMERA without them, no --world camera, no "
                       "usable images); its detections are skipped");
      continue;
    }
    network.push_back(camera);
  }

  if (const auto v = NumericParam(log, "sim_max_view_angle_deg"); v && *v > 0.0 && *v <= 180.0) {
    options.max_view_angle_rad = *v / kRadToDeg;
  } else if (world.has_value()) {
    options.max_view_angle_rad = world->max_view_angle_rad;
  }

  camnet::CameraNetworkEkf ekf(options, target, network, camnet::InitialPoseOfRunLog(log));
  double robot_nees_sum = 0.0;
  int robot_nees_count = 0;
  const camnet::RunLogFilterReport filtered = camnet::FilterRunLog(
      log, &ekf, [&](const TruePose& truth, const camnet::CameraNetworkEkf& f) {
        robot_nees_sum += f.RobotNees(truth.pose_map_robot);
        ++robot_nees_count;
      });

  // Per camera: detections used and skipped; warnings for what was skipped.
  std::map<std::string, int> skipped, deferred;
  std::set<std::string> known;
  for (const camnet::NetworkCamera& c : network) known.insert(c.id);
  for (const camnet::DetectionGroup& g : filtered.groups) {
    const camnet::UpdateReport& r = g.report;
    for (const camnet::TagRejection& t : r.rejected_tags) {
      ++skipped[g.camera_id];
      warnings.Add(camnet::OutcomeName(t.reason), where(g.detections[t.tag_index]),
                   "camera '" + g.camera_id + "': " + t.message);
    }
    switch (r.outcome) {
      case camnet::DetectionOutcome::kUpdated:
      case camnet::DetectionOutcome::kInitialized:
        break;
      case camnet::DetectionOutcome::kInitializationDeferred:
        // Normal while a camera has only seen the target head-on: not a warning.
        deferred[g.camera_id] += static_cast<int>(g.detections.size());
        break;
      case camnet::DetectionOutcome::kUnknownCamera:
        // A declared camera without intrinsics (warned about once above).
        skipped[g.camera_id] += static_cast<int>(g.detections.size());
        break;
      default:
        if (r.rejected_tags.size() < g.detections.size()) {
          skipped[g.camera_id] += static_cast<int>(g.detections.size() - r.rejected_tags.size());
          warnings.Add(camnet::OutcomeName(r.outcome), where(g.detections.front()),
                       "camera '" + g.camera_id + "': " + r.message);
        }
        break;
    }
  }

  // Outputs.
  io::EnsureDirectory(args.out);
  const std::filesystem::path out(args.out);
  std::vector<io::CameraRecord> records;
  nlohmann::json cameras_json = nlohmann::json::array();
  nlohmann::json never_seen = nlohmann::json::array();
  std::vector<double> position_errors, rotation_errors;
  const double three_sigma_nees = camnet::ChiSquareQuantile(0.9973, 6);
  int calibrated = 0, within_three_sigma = 0, with_truth = 0;
  for (const DeclaredCamera& declared : log.cameras) {
    const std::string& id = declared.id;
    nlohmann::json j{
        {"id", id},
        {"intrinsics_source", intrinsics_source[id]},
        {"images_with_target", images.views.count(id) > 0 ? images.views.at(id).size() : 0},
        {"detections_skipped", skipped[id]},
        {"detections_deferred", deferred[id]}};
    const auto net = std::find_if(network.begin(), network.end(),
                                  [&](const camnet::NetworkCamera& c) { return c.id == id; });
    if (intrinsics_json.count(id) > 0) j["intrinsics_from_images"] = intrinsics_json[id];
    if (net == network.end()) {
      j["status"] = "no_intrinsics";
      j["detections_used"] = 0;
      cameras_json.push_back(j);
      continue;
    }
    io::CameraRecord record;
    record.camera.id = id;
    record.camera.intrinsics = net->intrinsics;
    record.camera.max_detection_range_m = net->max_detection_range_m;
    if (!ekf.IsMapped(id)) {
      record.seen = false;
      j["status"] = "unseen";
      j["detections_used"] = 0;
      never_seen.push_back(id);
      records.push_back(record);
      cameras_json.push_back(j);
      continue;
    }
    ++calibrated;
    const Pose3 pose = ekf.camera_pose(id);
    const camnet::Matrix6d cov = ekf.camera_covariance(id);
    record.camera.pose_map_camera = pose;
    record.covariance = cov;
    record.num_detections = ekf.num_detections(id);
    records.push_back(record);
    j["status"] = "calibrated";
    j["detections_used"] = record.num_detections;
    j["T_map_camera"] = PoseJson(pose);
    j["sigma_position_m"] = {std::sqrt(cov(0, 0)), std::sqrt(cov(1, 1)), std::sqrt(cov(2, 2))};
    j["sigma_rotation_deg"] = {std::sqrt(cov(3, 3)) * kRadToDeg, std::sqrt(cov(4, 4)) * kRadToDeg,
                               std::sqrt(cov(5, 5)) * kRadToDeg};
    j["uncertainty"] = UncertaintyJson(camnet::GaussianUncertainty(cov));
    const auto truth = log.true_camera_poses.find(id);
    if (truth != log.true_camera_poses.end()) {
      ++with_truth;
      const camnet::Vector6d e = camnet::CameraPoseError(pose, truth->second);
      const double nees = ekf.CameraNees(id, truth->second);
      bool inside = nees <= three_sigma_nees;
      for (int i = 0; i < 6; ++i) inside = inside && std::abs(e[i]) <= 3.0 * std::sqrt(cov(i, i));
      within_three_sigma += inside ? 1 : 0;
      position_errors.push_back(e.head<3>().norm());
      rotation_errors.push_back(e.tail<3>().norm() * kRadToDeg);
      j["truth"] = {{"position_error_m", e.head<3>().norm()},
                    {"position_error_xyz_m", {e[0], e[1], e[2]}},
                    {"rotation_error_deg", e.tail<3>().norm() * kRadToDeg},
                    {"nees", nees},
                    {"within_3_sigma", inside}};
    }
    cameras_json.push_back(j);
  }
  io::WriteCamerasYaml(records, (out / "cameras.yaml").string());

  const double runtime_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  nlohmann::json report;
  report["log"] = args.log;
  if (world.has_value()) report["world"] = args.world;
  report["runtime_s"] = runtime_s;
  report["messages"] = {{"odometry", log.odometry.size()},
                        {"detections", log.detections.size()},
                        {"images", logged_images},
                        {"true_poses", log.true_poses.size()},
                        {"lines", read_report.lines}};
  report["noise"] = {{"pixel_stddev_px", options.pixel_noise_stddev_px},
                     {"pixel_source", pixel_source},
                     {"odometry_alphas", options.odometry_noise.alphas},
                     {"odometry_source", odometry_source},
                     {"motion_source", motion_source},
                     {"gate_probability", options.gate_probability}};
  report["filter"] = {{"updates", ekf.num_updates()},
                      {"gated", ekf.num_gated()},
                      {"detection_groups", filtered.groups.size()}};
  report["cameras"] = cameras_json;
  report["cameras_calibrated"] = calibrated;
  report["cameras_never_seen"] = never_seen;
  report["camera_map"] = UncertaintyJson(ekf.CameraMapUncertainty());
  const Pose2& robot = ekf.pose_map_robot();
  report["robot"] = {{"final_pose", {robot.x, robot.y, robot.yaw}},
                     {"uncertainty", UncertaintyJson(ekf.RobotUncertainty())}};
  if (robot_nees_count > 0) {
    report["robot"]["nees_mean_over_true_poses"] = robot_nees_sum / robot_nees_count;
    report["robot"]["nees_final"] = ekf.RobotNees(log.true_poses.back().pose_map_robot);
  }
  if (with_truth > 0) {
    int dof = 0;
    const double map_nees = ekf.CameraMapNees(log.true_camera_poses, &dof);
    report["errors_vs_truth"] = {
        {"cameras", with_truth},
        {"position_median_m", Median(position_errors)},
        {"position_max_m", *std::max_element(position_errors.begin(), position_errors.end())},
        {"rotation_median_deg", Median(rotation_errors)},
        {"rotation_max_deg", *std::max_element(rotation_errors.begin(), rotation_errors.end())},
        {"within_3_sigma", within_three_sigma},
        {"camera_map_nees", map_nees},
        {"camera_map_nees_dof", dof}};
  }
  report["images"] = {{"frames", images.images},
                      {"unreadable", images.unreadable},
                      {"without_target_tags", images.without_target_tags},
                      {"foreign_tags", images.foreign_tags},
                      {"target_detections", images.detections}};
  report["warnings"] = warnings.ToJson();
  io::TextWriter report_file((out / "report.json").string());
  report_file.Write(report.dump(2) + "\n");
  report_file.Commit();

  nlohmann::json summary{
      {"cameras_calibrated", calibrated},
      {"cameras_never_seen", never_seen},
      {"warnings", warnings.total()},
      {"runtime_s", runtime_s},
      {"files",
       {{"cameras", (out / "cameras.yaml").string()}, {"report", (out / "report.json").string()}}}};
  if (with_truth > 0) summary["errors_vs_truth"] = report["errors_vs_truth"];
  return {report, summary};
}

namespace {

int RunCalibrate(const CalibrateArgs& args) {
  std::cout << Calibrate(args).summary.dump(2) << std::endl;
  return kExitOk;
}

}  // namespace

void AddCalibrateCommand(CLI::App* app, CommandRunner* selected) {
  auto args = std::make_shared<CalibrateArgs>();
  CLI::App* sub = AddCommand(
      app, "calibrate",
      "Offline camera-network calibration from a run log (EKF over odometry and tag detections)",
      selected, [args]() { return RunCalibrate(*args); });
  sub->add_option("--log", args->log, "run log (CARMEN + SL_* lines)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--out", args->out, "output directory (cameras.yaml, report.json)")->required();
  sub->add_option("--world", args->world,
                  "world file: intrinsics of cameras the log declares without them, the target "
                  "and noise models when the log lacks them")
      ->check(CLI::ExistingFile);
  sub->add_option("--pixel-noise", args->pixel_noise_px,
                  "corner noise, px (default: the log's PARAM sim_pixel_noise_px, the world's, "
                  "or 0.5)");
  sub->add_option("--gate", args->gate_probability,
                  "chi-square gate probability of the innovation test (1 = no gate)")
      ->check(CLI::Range(1e-9, 1.0))
      ->capture_default_str();
  sub->add_option("--trajectory", args->trajectory,
                  "TUM trajectory of the same run (e.g. trajectory.tum of `sightline slam`): its "
                  "relative motions, interpolated to the ODOM time stamps, replace the odometry")
      ->check(CLI::ExistingFile);
  sub->add_option("--trajectory-alphas", args->trajectory_alphas,
                  "noise of the --trajectory's motions: the 4 alphas of the odometry model "
                  "(Probabilistic Robotics Table 5.6) per ODOM increment")
      ->expected(4)
      ->check(NonNegativeValues(4))
      ->capture_default_str();
  sub->add_flag("--intrinsics-from-images", args->intrinsics_from_images,
                "estimate the intrinsics of every camera with images from them, even where the "
                "log or --world gives intrinsics (without it: only for cameras that have none)");
  sub->add_option("--max-calibration-views", args->max_calibration_views,
                  "when SL_CAMERA gives no image size: at most this many of a camera's images "
                  "(evenly spread) for the first guess of its intrinsics")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
}

}  // namespace sightline::cli
