// sightline crosscheck: the camera-network EKF, the run-log smoother and
// (optionally) a SLAM trajectory of the same run, compared (issue #5 item 4).
//
//   1. The log is read strictly: a malformed line (a detection naming an
//      undeclared camera, a truncated line, ...) is an error naming its file
//      and line (exit 1); calibrate, which skips such lines, is the tool for
//      a damaged log.
//   2. The EKF runs exactly as `sightline calibrate` runs it (Calibrate(),
//      cmd_calibrate.h), over the log's odometry (or, with --motion
//      trajectory, over --trajectory as calibrate --trajectory does), writing
//      DIR/cameras.yaml and DIR/report.json.
//   3. The smoother (estimation/smoother/run_log_smoother.h) runs over the
//      same motion input and detections with the noise the EKF used, its
//      cameras started from the EKF's estimates; with --fuse-trajectory it
//      also takes the trajectory's relative motions as constraints on top of
//      the odometry. With either, the trajectory comparison below is no
//      longer independent, and the trajectory's motions get a robust loss
//      (--trajectory-loss: a SLAM trajectory jumps where its scan matcher
//      corrects itself). The smoother's cost per degree of freedom (about 1
//      when the noise models describe the data) is reported with it.
//   4. Per camera: EKF vs smoother extrinsics (cm, deg, Mahalanobis distance
//      with the sum of both covariances; estimation/smoother/crosscheck.h says
//      why the sum is conservative); per keyframe: --trajectory vs the
//      smoother (m, deg, Mahalanobis with the smoother's marginal where it
//      computed one, plus the trajectory's random-walk noise of
//      --trajectory-alphas). Differences beyond 3 sigma (chi-square quantile
//      of 0.9973) are flagged. With ground truth in the log (SL_TRUE_CAMERA,
//      TRUEPOS) the errors of every estimate are reported too.
//
// Outputs: DIR/crosscheck.json (everything), DIR/cameras_smoother.yaml (the
// smoother's cameras with their 6x6 covariances), DIR/trajectory_smoother.tum
// (its keyframes), the comparison added to DIR/report.json under
// "crosscheck"; a short summary for people on stdout. Flags are findings,
// not failures: the exit code is 0 unless the input is bad (1) or the
// smoother fails (4).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "estimation/camnet/corner_model.h"
#include "estimation/camnet/run_log_filter.h"
#include "estimation/smoother/crosscheck.h"
#include "estimation/smoother/run_log_smoother.h"
#include "frontends/io/cameras_yaml.h"
#include "frontends/io/carmen.h"
#include "frontends/io/text_io.h"
#include "frontends/io/tum.h"
#include "frontends/io/world_file.h"
#include "tools/sightline/cmd_calibrate.h"
#include "tools/sightline/command.h"

namespace sightline::cli {

namespace {

constexpr double kRadToDeg = 180.0 / M_PI;
constexpr size_t kMaxListedWarnings = 1000;

struct CrosscheckArgs {
  std::string log;
  std::string out;
  std::string world;
  std::string trajectory;
  std::vector<double> trajectory_alphas{1e-5, 1e-7, 1e-4, 1e-6};
  std::string motion = "odometry";  // or "trajectory"
  bool fuse_trajectory = false;
  double pixel_noise_px = 0.0;
  double gate_probability = 0.9999;
  double keyframe_spacing_m = 0.5;
  std::string loss = "huber";
  double loss_scale = 3.0;
  std::string trajectory_loss = "huber";
  double trajectory_loss_scale = 3.0;
  double pose_covariance_spacing_m = 1.0;
  int max_iterations = 200;
  int threads = 1;
};

nlohmann::json SigmaJson(const smoother::Matrix6d& c) {
  return {{"sigma_position_m", {std::sqrt(c(0, 0)), std::sqrt(c(1, 1)), std::sqrt(c(2, 2))}},
          {"sigma_rotation_deg",
           {std::sqrt(c(3, 3)) * kRadToDeg, std::sqrt(c(4, 4)) * kRadToDeg,
            std::sqrt(c(5, 5)) * kRadToDeg}}};
}

nlohmann::json SpreadJson(const smoother::Spread& s, double scale = 1.0) {
  return {{"count", s.count},
          {"mean", s.mean * scale},
          {"median", s.median * scale},
          {"max", s.max * scale}};
}

// A finite number, or null (JSON has no infinity).
nlohmann::json Number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nullptr; }

// The reader rejects decreasing time stamps with file:line.
std::vector<std::pair<double, Pose2>> ReadTrajectory(const std::string& path) {
  std::vector<std::pair<double, Pose2>> out;
  for (const io::StampedPose2& p : io::ReadTumTrajectory2d(path))
    out.emplace_back(p.time_s, p.pose);
  if (out.empty()) throw InputError(path, 0, "no poses");
  return out;
}

smoother::RobustLoss Loss(const std::string& name, double scale) {
  smoother::RobustLoss loss;
  loss.type = name == "huber"    ? smoother::RobustLoss::Type::kHuber
              : name == "cauchy" ? smoother::RobustLoss::Type::kCauchy
                                 : smoother::RobustLoss::Type::kNone;
  loss.scale = scale;
  return loss;
}

std::string Fixed(double v, int decimals) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(decimals) << v;
  return s.str();
}

int RunCrosscheck(const CrosscheckArgs& args) {
  const auto start = std::chrono::steady_clock::now();
  // 1. Strict read.
  io::CarmenReadReport read_report;
  const RunLog log = io::ReadCarmenLog(args.log, {}, &read_report);
  if (log.odometry.empty()) {
    throw InputError(args.log, 0, "no ODOM messages (the smoother's keyframes come from them)");
  }
  std::optional<World> world;
  if (!args.world.empty()) world = io::ReadWorldFile(args.world);
  TargetModel target;
  if (log.target.has_value()) {
    target = *log.target;
  } else if (world.has_value()) {
    target = world->target;
  } else {
    throw InputError(args.log, 0,
                     "no SL_TARGET declares the robot target (give the world with --world)");
  }
  const bool trajectory_motion = args.motion == "trajectory";
  if (trajectory_motion && args.trajectory.empty()) {
    throw InputError("--motion trajectory needs --trajectory");
  }
  if (trajectory_motion && args.fuse_trajectory) {
    throw InputError(
        "--fuse-trajectory adds the trajectory to the odometry; with --motion "
        "trajectory it already is the motion input");
  }
  std::vector<std::pair<double, Pose2>> trajectory;
  if (!args.trajectory.empty()) trajectory = ReadTrajectory(args.trajectory);
  OdometryNoise trajectory_noise;
  for (size_t i = 0; i < 4; ++i) trajectory_noise.alphas[i] = args.trajectory_alphas[i];

  // 2. The EKF, as calibrate runs it.
  CalibrateArgs calibrate;
  calibrate.log = args.log;
  calibrate.out = args.out;
  calibrate.world = args.world;
  calibrate.pixel_noise_px = args.pixel_noise_px;
  calibrate.gate_probability = args.gate_probability;
  if (trajectory_motion) {
    calibrate.trajectory = args.trajectory;
    calibrate.trajectory_alphas = args.trajectory_alphas;
  }
  const auto ekf_start = std::chrono::steady_clock::now();
  CalibrationOutput calibration = Calibrate(calibrate);
  const double ekf_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - ekf_start).count();
  const std::filesystem::path out(args.out);
  const std::vector<io::CameraRecord> ekf_cameras =
      io::ReadCamerasYaml((out / "cameras.yaml").string());

  // 3. The smoother, with the EKF's noise.
  smoother::RunLogSmootherOptions options;
  const nlohmann::json& noise = calibration.report["noise"];
  options.pixel_noise_stddev_px = noise["pixel_stddev_px"].get<double>();
  options.odometry_noise.alphas = noise["odometry_alphas"].get<std::array<double, 4>>();
  options.keyframe_spacing_m = args.keyframe_spacing_m;
  options.corner_loss = Loss(args.loss, args.loss_scale);
  // A SLAM trajectory jumps where its scan matcher corrects itself.
  const smoother::RobustLoss trajectory_loss =
      Loss(args.trajectory_loss, args.trajectory_loss_scale);
  if (trajectory_motion) options.motion_loss = trajectory_loss;
  options.pose_covariance_spacing_m = args.pose_covariance_spacing_m;
  options.solver.max_iterations = args.max_iterations;
  options.solver.num_threads = args.threads;
  std::vector<smoother::SmootherCamera> cameras;
  for (const io::CameraRecord& r : ekf_cameras) {
    smoother::SmootherCamera c;
    c.id = r.camera.id;
    c.intrinsics = r.camera.intrinsics;
    if (r.seen && !r.intrinsics_only) c.initial_pose_map_camera = r.camera.pose_map_camera;
    cameras.push_back(c);
  }
  smoother::TrajectoryConstraints constraints;
  const bool fuse = args.fuse_trajectory && !trajectory.empty();
  if (fuse) {
    constraints.poses = trajectory;
    constraints.noise = trajectory_noise;
    constraints.loss = trajectory_loss;
  }
  // The motion input the EKF had (calibrate --trajectory replaces the ODOM
  // poses the same way).
  RunLog motion_log;
  if (trajectory_motion) {
    motion_log = log;
    camnet::ReplaceOdometryWithTrajectory(trajectory, &motion_log);
  }
  const smoother::RunLogSmootherSummary smoothed =
      smoother::SmoothRunLog(trajectory_motion ? motion_log : log, target, cameras, options,
                             fuse ? &constraints : nullptr);

  // Where each detection is in the file, for the skipped ones.
  const std::vector<int> detection_line = DetectionLines(log, read_report);
  nlohmann::json warnings = nlohmann::json::array();
  for (const smoother::SkippedDetection& s : smoothed.skipped) {
    if (warnings.size() >= kMaxListedWarnings) break;
    warnings.push_back({{"kind", s.reason},
                        {"where", args.log + ":" + std::to_string(detection_line[s.detection])},
                        {"message", s.message}});
  }

  // 4. Comparisons.
  const double camera_threshold = smoother::ThreeSigmaThreshold(6);
  const double pose_threshold = smoother::ThreeSigmaThreshold(3);
  nlohmann::json cameras_json = nlohmann::json::array();
  nlohmann::json flagged_cameras = nlohmann::json::array();
  std::vector<double> ekf_position_errors, ekf_rotation_errors, smoother_position_errors,
      smoother_rotation_errors;
  int compared = 0;
  std::vector<std::string> lines;
  for (size_t i = 0; i < ekf_cameras.size(); ++i) {
    const io::CameraRecord& ekf = ekf_cameras[i];
    const smoother::SmoothedCamera& sm = smoothed.cameras[i];
    nlohmann::json j{{"id", ekf.camera.id}};
    const bool ekf_has = ekf.seen && ekf.covariance.has_value();
    j["ekf"] = {{"calibrated", ekf_has}, {"detections", ekf.num_detections}};
    if (ekf_has) {
      j["ekf"]["T_map_camera"] = PoseJson(ekf.camera.pose_map_camera);
      j["ekf"].update(SigmaJson(*ekf.covariance));
    }
    j["smoother"] = {{"estimated", sm.estimated},
                     {"initialization", sm.initialization},
                     {"detections", sm.detections}};
    if (sm.estimated) {
      j["smoother"]["T_map_camera"] = PoseJson(sm.pose_map_camera);
      j["smoother"]["initial_rms_px"] = sm.initial_rms_px;
      j["smoother"]["final_rms_px"] = sm.final_rms_px;
      if (sm.covariance.has_value()) j["smoother"].update(SigmaJson(*sm.covariance));
    }
    if (ekf_has && sm.estimated && sm.covariance.has_value()) {
      const smoother::CameraComparison c =
          smoother::CompareCameras(ekf.camera.id, ekf.camera.pose_map_camera, *ekf.covariance,
                                   sm.pose_map_camera, *sm.covariance);
      ++compared;
      j["difference"] = {
          {"position_cm", 100.0 * c.position_difference_m},
          {"rotation_deg", c.rotation_difference_rad * kRadToDeg},
          {"vector", std::vector<double>(c.difference.data(), c.difference.data() + 6)},
          {"mahalanobis_sq", Number(c.mahalanobis_sq)},
          {"mahalanobis", Number(std::sqrt(c.mahalanobis_sq))}};
      j["flagged"] = c.flagged;
      if (c.flagged) flagged_cameras.push_back(ekf.camera.id);
      lines.push_back("  " + ekf.camera.id + "  EKF vs smoother " +
                      Fixed(100.0 * c.position_difference_m, 1) + " cm " +
                      Fixed(c.rotation_difference_rad * kRadToDeg, 2) + " deg, Mahalanobis " +
                      Fixed(std::sqrt(c.mahalanobis_sq), 2) + (c.flagged ? "  FLAGGED" : ""));
    } else {
      j["difference"] = nullptr;
      j["flagged"] = false;
      lines.push_back("  " + ekf.camera.id + "  not compared (" +
                      (!ekf_has ? std::string("EKF: not calibrated")
                                : "smoother: " + (sm.estimated ? std::string("no covariance")
                                                               : sm.initialization)) +
                      ")");
    }
    const auto truth = log.true_camera_poses.find(ekf.camera.id);
    if (truth != log.true_camera_poses.end()) {
      nlohmann::json t = nlohmann::json::object();
      if (ekf_has) {
        const camnet::Vector6d e =
            camnet::CameraPoseError(ekf.camera.pose_map_camera, truth->second);
        t["ekf_position_error_m"] = e.head<3>().norm();
        t["ekf_rotation_error_deg"] = e.tail<3>().norm() * kRadToDeg;
        ekf_position_errors.push_back(e.head<3>().norm());
        ekf_rotation_errors.push_back(e.tail<3>().norm());
      }
      if (sm.estimated) {
        const camnet::Vector6d e = camnet::CameraPoseError(sm.pose_map_camera, truth->second);
        t["smoother_position_error_m"] = e.head<3>().norm();
        t["smoother_rotation_error_deg"] = e.tail<3>().norm() * kRadToDeg;
        smoother_position_errors.push_back(e.head<3>().norm());
        smoother_rotation_errors.push_back(e.tail<3>().norm());
        if (sm.covariance.has_value()) {
          t["smoother_nees"] = Number(e.dot(sm.covariance->ldlt().solve(e)));
        }
      }
      j["truth"] = t;
    }
    cameras_json.push_back(j);
  }

  std::vector<double> odometry_times;
  for (const OdometryReading& o : log.odometry) odometry_times.push_back(o.time_s);
  std::vector<double> keyframe_times;
  for (const smoother::SmoothedKeyframe& k : smoothed.keyframes) keyframe_times.push_back(k.time_s);
  nlohmann::json trajectory_json = nullptr;
  int flagged_poses = 0;
  std::string trajectory_line;
  if (!trajectory.empty()) {
    const smoother::TrajectoryComparison tc =
        smoother::CompareTrajectory(smoothed, trajectory, odometry_times, trajectory_noise);
    flagged_poses = tc.flagged;
    nlohmann::json poses = nlohmann::json::array();
    nlohmann::json flagged_times = nlohmann::json::array();
    for (const smoother::PoseComparison& p : tc.poses) {
      poses.push_back({p.time_s, p.translation_m, p.rotation_rad * kRadToDeg,
                       p.mahalanobis_sq.has_value() ? Number(*p.mahalanobis_sq) : nullptr});
      if (p.flagged) flagged_times.push_back(p.time_s);
    }
    trajectory_json = {
        {"file", args.trajectory},
        {"fused_into_smoother", fuse},
        {"motion_input", trajectory_motion},
        {"independent", !fuse && !trajectory_motion},
        {"noise_alphas", trajectory_noise.alphas},
        {"keyframes_compared", tc.poses.size()},
        {"keyframes_outside", tc.outside},
        {"translation_mean_m", tc.translation_mean_m},
        {"translation_max_m", tc.translation_max_m},
        {"rotation_mean_deg", tc.rotation_mean_rad * kRadToDeg},
        {"rotation_max_deg", tc.rotation_max_rad * kRadToDeg},
        {"with_covariance", tc.with_covariance},
        {"mahalanobis_sq_max", Number(tc.mahalanobis_sq_max)},
        {"poses_flagged", tc.flagged},
        {"flagged", tc.flagged > 0},
        {"flagged_times_s", flagged_times},
        {"poses_columns", {"time_s", "translation_m", "rotation_deg", "mahalanobis_sq"}},
        {"poses", poses}};
    trajectory_line = "trajectory vs smoother: " + std::to_string(tc.poses.size()) +
                      " keyframes, translation mean " + Fixed(tc.translation_mean_m, 3) +
                      " m max " + Fixed(tc.translation_max_m, 3) + " m, rotation mean " +
                      Fixed(tc.rotation_mean_rad * kRadToDeg, 2) + " deg max " +
                      Fixed(tc.rotation_max_rad * kRadToDeg, 2) + " deg; " +
                      std::to_string(tc.flagged) + " of " + std::to_string(tc.with_covariance) +
                      " poses with marginals beyond 3 sigma (chi2(3) > " +
                      Fixed(pose_threshold, 2) + ")" +
                      (fuse || trajectory_motion ? " [not independent: the smoother used it]" : "");
  }

  nlohmann::json truth_json = nullptr;
  if (!log.true_camera_poses.empty() || !log.true_poses.empty()) {
    truth_json = nlohmann::json::object();
    truth_json["cameras"] = {
        {"ekf",
         {{"position_m", SpreadJson(smoother::SpreadOf(ekf_position_errors))},
          {"rotation_deg", SpreadJson(smoother::SpreadOf(ekf_rotation_errors), kRadToDeg)}}},
        {"smoother",
         {{"position_m", SpreadJson(smoother::SpreadOf(smoother_position_errors))},
          {"rotation_deg", SpreadJson(smoother::SpreadOf(smoother_rotation_errors), kRadToDeg)}}}};
    if (!log.true_poses.empty()) {
      std::vector<std::pair<double, Pose2>> truth_trajectory;
      for (const TruePose& t : log.true_poses)
        truth_trajectory.emplace_back(t.time_s, t.pose_map_robot);
      const std::vector<Pose2> true_at = smoother::TrajectoryAt(truth_trajectory, keyframe_times);
      const auto errors = [&](const std::vector<Pose2>& poses) {
        std::vector<double> dt, dr;
        for (size_t k = 0; k < poses.size(); ++k) {
          dt.push_back((poses[k].translation() - true_at[k].translation()).norm());
          dr.push_back(std::abs(NormalizeAngle(poses[k].yaw - true_at[k].yaw)));
        }
        return nlohmann::json{{"translation_m", SpreadJson(smoother::SpreadOf(dt))},
                              {"rotation_deg", SpreadJson(smoother::SpreadOf(dr), kRadToDeg)}};
      };
      std::vector<Pose2> smoothed_poses, odometry_poses;
      for (const smoother::SmoothedKeyframe& k : smoothed.keyframes) {
        smoothed_poses.push_back(k.pose_map_robot);
        odometry_poses.push_back(k.initial);
      }
      truth_json["keyframes"] = {{"smoother", errors(smoothed_poses)},
                                 {"motion_input", errors(odometry_poses)}};
      if (!trajectory.empty()) {
        truth_json["keyframes"]["trajectory"] =
            errors(smoother::TrajectoryAt(trajectory, keyframe_times));
      }
    }
  }

  const smoother::SmootherSummary& solve = smoothed.solve;
  nlohmann::json skipped_by_reason = nlohmann::json::object();
  for (const auto& [reason, n] : smoothed.skipped_by_reason) skipped_by_reason[reason] = n;
  const double runtime_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  nlohmann::json result;
  result["log"] = args.log;
  if (world.has_value()) result["world"] = args.world;
  result["runtime_s"] = runtime_s;
  result["ekf"] = {{"runtime_s", ekf_s},
                   {"report", (out / "report.json").string()},
                   {"cameras", (out / "cameras.yaml").string()},
                   {"cameras_calibrated", calibration.report["cameras_calibrated"]}};
  result["smoother"] = {
      {"keyframes", smoothed.keyframes.size()},
      {"odometry_factors", smoothed.odometry_factors},
      {"corner_factors", smoothed.corner_factors},
      {"trajectory_factors", smoothed.trajectory_factors},
      {"motion_input", trajectory_motion ? "trajectory " + args.trajectory : "odometry"},
      {"gauge", "keyframe 0 held at the first ODOM pose (the map frame, as the EKF defines it)"},
      {"noise",
       {{"pixel_stddev_px", options.pixel_noise_stddev_px},
        {"odometry_alphas", options.odometry_noise.alphas},
        {"corner_loss", args.loss},
        {"corner_loss_scale", args.loss_scale},
        {"trajectory_loss", args.trajectory_loss},
        {"trajectory_loss_scale", args.trajectory_loss_scale}}},
      {"initial_cost", solve.initial_cost},
      {"final_cost", solve.final_cost},
      {"cost_per_dof", smoothed.cost_per_dof},
      {"iterations", solve.iterations},
      {"termination", solve.termination},
      {"message", solve.message},
      {"build_time_s", smoothed.build_time_s},
      {"solve_time_s", solve.solve_time_s},
      {"covariance_time_s", smoothed.covariance_time_s},
      {"covariances", smoothed.covariances_computed},
      {"covariance_message", smoothed.covariance_message},
      {"detections_skipped", smoothed.skipped.size()},
      {"skipped_by_reason", skipped_by_reason},
      {"warnings", warnings}};
  result["thresholds"] = {{"probability", smoother::kThreeSigmaProbability},
                          {"camera_mahalanobis_sq", camera_threshold},
                          {"pose_mahalanobis_sq", pose_threshold},
                          {"covariance_of_difference",
                           "sum of both (conservative for estimates sharing data: "
                           "estimation/smoother/crosscheck.h)"}};
  result["cameras"] = cameras_json;
  result["cameras_compared"] = compared;
  result["cameras_flagged"] = flagged_cameras;
  result["trajectory"] = trajectory_json;
  result["flags"] = {{"cameras", flagged_cameras.size()},
                     {"poses", flagged_poses},
                     {"any", !flagged_cameras.empty() || flagged_poses > 0}};
  if (!truth_json.is_null()) result["errors_vs_truth"] = truth_json;

  // The smoother's own outputs.
  std::vector<io::CameraRecord> smoother_records;
  for (size_t i = 0; i < ekf_cameras.size(); ++i) {
    io::CameraRecord r = ekf_cameras[i];
    const smoother::SmoothedCamera& sm = smoothed.cameras[i];
    r.seen = sm.estimated;
    r.intrinsics_only = false;
    r.camera.pose_map_camera = sm.estimated ? sm.pose_map_camera : Pose3::Identity();
    r.covariance = sm.estimated ? sm.covariance : std::nullopt;
    r.num_detections = sm.detections;
    smoother_records.push_back(r);
  }
  io::WriteCamerasYaml(smoother_records, (out / "cameras_smoother.yaml").string());
  std::vector<io::StampedPose2> keyframes_tum;
  for (const smoother::SmoothedKeyframe& k : smoothed.keyframes) {
    keyframes_tum.push_back({k.time_s, k.pose_map_robot});
  }
  io::WriteTumTrajectory2d(keyframes_tum, (out / "trajectory_smoother.tum").string());
  result["files"] = {{"crosscheck", (out / "crosscheck.json").string()},
                     {"cameras_smoother", (out / "cameras_smoother.yaml").string()},
                     {"trajectory_smoother", (out / "trajectory_smoother.tum").string()},
                     {"report", (out / "report.json").string()}};
  io::TextWriter file((out / "crosscheck.json").string());
  file.Write(result.dump(2) + "\n");
  file.Commit();

  // The comparison in the calibration report (without the per-keyframe list).
  nlohmann::json in_report = result;
  in_report.erase("log");
  in_report.erase("ekf");
  if (in_report["trajectory"].is_object()) in_report["trajectory"].erase("poses");
  in_report["smoother"].erase("warnings");
  calibration.report["crosscheck"] = in_report;
  io::TextWriter report_file((out / "report.json").string());
  report_file.Write(calibration.report.dump(2) + "\n");
  report_file.Commit();

  // For people.
  std::cout << "crosscheck " << args.log << "\n"
            << "smoother: " << smoothed.keyframes.size() << " keyframes, "
            << smoothed.corner_factors << " corners, " << solve.termination << " after "
            << solve.iterations << " iterations, cost " << Fixed(solve.initial_cost, 1) << " -> "
            << Fixed(solve.final_cost, 1) << " (" << Fixed(smoothed.cost_per_dof, 2)
            << " per dof: 1 when the noise models fit), " << Fixed(solve.solve_time_s, 2)
            << " s (EKF " << Fixed(ekf_s, 2) << " s)\n"
            << "cameras: " << compared << " compared, " << flagged_cameras.size()
            << " beyond 3 sigma (chi2(6) > " << Fixed(camera_threshold, 2) << ")\n";
  for (const std::string& l : lines) std::cout << l << "\n";
  if (!trajectory_line.empty()) std::cout << trajectory_line << "\n";
  if (!truth_json.is_null() && !ekf_position_errors.empty()) {
    const auto e = smoother::SpreadOf(ekf_position_errors);
    const auto s = smoother::SpreadOf(smoother_position_errors);
    std::cout << "camera errors vs truth: EKF median " << Fixed(e.median, 3) << " m max "
              << Fixed(e.max, 3) << " m; smoother median " << Fixed(s.median, 3) << " m max "
              << Fixed(s.max, 3) << " m\n";
  }
  if (!smoothed.skipped.empty()) {
    std::cout << smoothed.skipped.size() << " detections not used by the smoother (see "
              << (out / "crosscheck.json").string() << ")\n";
  }
  if (!smoothed.covariance_message.empty()) {
    std::cout << "covariances: " << smoothed.covariance_message << "\n";
  }
  std::cout << "wrote " << (out / "crosscheck.json").string() << "\n";
  if (!solve.usable) {
    std::cerr << "sightline crosscheck: the smoother failed: " << solve.message << "\n";
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace

void AddCrosscheckCommand(CLI::App* app, CommandRunner* selected) {
  auto args = std::make_shared<CrosscheckArgs>();
  CLI::App* sub = AddCommand(
      app, "crosscheck",
      "Cross-check the camera-network EKF, the run-log smoother and a SLAM trajectory on a run log",
      selected, [args]() { return RunCrosscheck(*args); });
  sub->add_option("--log", args->log, "run log (CARMEN + SL_* lines)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--out", args->out,
                  "output directory (crosscheck.json, report.json, cameras.yaml, "
                  "cameras_smoother.yaml, trajectory_smoother.tum)")
      ->required();
  sub->add_option("--world", args->world,
                  "world file (intrinsics, target and noise the log lacks), as for calibrate")
      ->check(CLI::ExistingFile);
  sub->add_option("--trajectory", args->trajectory,
                  "TUM trajectory of the same run to compare with the smoother's (e.g. the RBPF's "
                  "trajectory.tum)")
      ->check(CLI::ExistingFile);
  sub->add_option("--trajectory-alphas", args->trajectory_alphas,
                  "noise of --trajectory: Table 5.6 alphas per ODOM increment (its random-walk "
                  "covariance in the comparison; its constraints with --fuse-trajectory)")
      ->expected(4)
      ->check(NonNegativeValues(4))
      ->capture_default_str();
  sub->add_option("--motion", args->motion,
                  "motion input of both the EKF and the smoother: the log's odometry, or "
                  "--trajectory interpolated to the ODOM stamps with --trajectory-alphas (as "
                  "calibrate --trajectory)")
      ->check(CLI::IsMember({"odometry", "trajectory"}))
      ->capture_default_str();
  sub->add_flag("--fuse-trajectory", args->fuse_trajectory,
                "also constrain the smoother with the trajectory's relative motions (the "
                "trajectory comparison is then not independent)");
  sub->add_option("--pixel-noise", args->pixel_noise_px,
                  "corner noise, px (default: as calibrate: PARAM sim_pixel_noise_px, world, 0.5)");
  sub->add_option("--gate", args->gate_probability, "the EKF's chi-square gate probability")
      ->check(CLI::Range(1e-9, 1.0))
      ->capture_default_str();
  sub->add_option("--keyframe-spacing", args->keyframe_spacing_m,
                  "smoother keyframes between detections, m of odometry")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--loss", args->loss, "robust loss on the corner residuals")
      ->check(CLI::IsMember({"huber", "cauchy", "none"}))
      ->capture_default_str();
  sub->add_option("--loss-scale", args->loss_scale,
                  "robust loss scale, in pixel-noise sigmas of a corner's residual")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--trajectory-loss", args->trajectory_loss,
                  "robust loss on the trajectory's motions (--fuse-trajectory, --motion "
                  "trajectory): SLAM trajectories jump where the scan matcher corrects")
      ->check(CLI::IsMember({"huber", "cauchy", "none"}))
      ->capture_default_str();
  sub->add_option("--trajectory-loss-scale", args->trajectory_loss_scale,
                  "its scale, in sigmas of a keyframe-to-keyframe motion")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--pose-covariance-spacing", args->pose_covariance_spacing_m,
                  "marginal covariances of keyframes this far apart, m (0: none)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  sub->add_option("--max-iterations", args->max_iterations, "smoother iterations")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--threads", args->threads, "smoother threads")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
}

}  // namespace sightline::cli
