#include "estimation/smoother/run_log_smoother.h"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <set>

#include "estimation/camnet/corner_model.h"
#include "estimation/camnet/pose_solver.h"
#include "estimation/camnet/run_log_filter.h"
#include "estimation/geometry/error.h"
#include "estimation/rbpf/motion_model.h"
#include "estimation/smoother/factors.h"

namespace sightline::smoother {

namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// One camera's tags at one time (camnet::FilterRunLog's grouping).
struct Group {
  int camera = -1;           // index into the cameras
  size_t keyframe_odom = 0;  // ODOM index the group is taken at
  std::vector<size_t> tags;  // detection indices that passed the checks
  int keyframe = -1;         // index into the keyframes
};

std::array<double, 7> Se3Parameters(const Pose3& pose) {
  const Eigen::Quaterniond q = Eigen::Quaterniond(pose.rotation()).normalized();
  return {pose.translation().x(),
          pose.translation().y(),
          pose.translation().z(),
          q.x(),
          q.y(),
          q.z(),
          q.w()};
}

}  // namespace

RelativeMotion ComposeOdometry(const std::vector<Pose2>& poses, size_t first, size_t last,
                               const OdometryNoise& noise, double min_increment_variance) {
  assert(first <= last && last < poses.size());
  const auto& a = noise.alphas;
  Pose2 x;  // the relative pose, in the frame of poses[first]
  Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
  for (size_t k = first; k < last; ++k) {
    const rbpf::OdometryIncrement u = rbpf::Decompose(poses[k], poses[k + 1]);
    const double r1 = u.rot1 * u.rot1, t2 = u.trans * u.trans, r2 = u.rot2 * u.rot2;
    const Eigen::Vector3d var(std::max(min_increment_variance, a[0] * r1 + a[1] * t2),
                              std::max(min_increment_variance, a[2] * t2 + a[3] * (r1 + r2)),
                              std::max(min_increment_variance, a[0] * r2 + a[1] * t2));
    const double heading = x.yaw + u.rot1;
    const double c = std::cos(heading), sn = std::sin(heading);
    Eigen::Matrix3d f = Eigen::Matrix3d::Identity();
    f(0, 2) = -u.trans * sn;
    f(1, 2) = u.trans * c;
    Eigen::Matrix3d j;
    j << -u.trans * sn, c, 0.0,  //
        u.trans * c, sn, 0.0,    //
        1.0, 0.0, 1.0;
    s = f * s * f.transpose() + j * var.asDiagonal() * j.transpose();
    x = rbpf::ApplyIncrement(x, u);
  }
  RelativeMotion out;
  out.measurement = Between(poses[first], poses[last]);
  // e_t = R_z^T dt: rotate the translation block into the measurement's end frame.
  Eigen::Matrix3d t = Eigen::Matrix3d::Identity();
  t.topLeftCorner<2, 2>() = out.measurement.rotation().transpose();
  out.covariance = t * s * t.transpose();
  out.covariance = 0.5 * (out.covariance + out.covariance.transpose()).eval();
  return out;
}

std::vector<Pose2> TrajectoryAt(const std::vector<std::pair<double, Pose2>>& trajectory,
                                const std::vector<double>& times, std::vector<bool>* outside) {
  // camnet's interpolation works on the ODOM messages of a run log.
  RunLog stamps;
  for (double t : times) {
    OdometryReading o;
    o.time_s = t;
    stamps.odometry.push_back(o);
  }
  camnet::ReplaceOdometryWithTrajectory(trajectory, &stamps);
  std::vector<Pose2> out;
  out.reserve(times.size());
  for (const OdometryReading& o : stamps.odometry) out.push_back(o.pose_odom_robot);
  if (outside != nullptr) {
    outside->clear();
    for (double t : times) {
      outside->push_back(trajectory.empty() || t < trajectory.front().first ||
                         t > trajectory.back().first);
    }
  }
  return out;
}

Matrix6d TangentToRightPerturbation(const Pose3& pose, const Matrix6d& tangent_covariance) {
  Matrix6d c = Matrix6d::Identity();
  c.bottomRightCorner<3, 3>() = pose.linear().transpose();
  return c * tangent_covariance * c.transpose();
}

RunLogSmootherOptions::RunLogSmootherOptions() {
  // On wheel odometry the start (odometry keyframes, EKF cameras) is metres
  // from the optimum, along a long flat valley of the cost (the heading
  // between cameras is barely determined). Measured on the hospital demo run:
  // dogleg stalls 3 above the optimum after 200 iterations, monotonic
  // Levenberg-Marquardt needs ~180, non-monotonic LM 70. The tight function
  // tolerance is needed for the same reason: at 1e-6 LM stops in the valley,
  // metres from the optimum.
  solver.trust_region = SmootherOptions::TrustRegion::kLevenbergMarquardt;
  solver.max_iterations = 200;
  solver.use_nonmonotonic_steps = true;
  solver.function_tolerance = 1e-10;
}

bool RunLogSmootherOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& s) {
    if (why != nullptr) *why = s;
    return false;
  };
  auto positive = [](double v) { return v > 0.0 && std::isfinite(v); };
  if (!positive(pixel_noise_stddev_px)) return fail("pixel_noise_stddev_px must be > 0");
  if (!odometry_noise.IsValid()) return fail("odometry alphas must be >= 0 and finite");
  if (!(min_increment_variance >= 0.0) || !(min_motion_variance >= 0.0)) {
    return fail("the variance floors must be >= 0");
  }
  if (!positive(keyframe_spacing_m) || !positive(keyframe_spacing_rad)) {
    return fail("keyframe spacings must be > 0");
  }
  if (corner_loss.type != RobustLoss::Type::kNone && !positive(corner_loss.scale)) {
    return fail("the corner loss scale must be > 0");
  }
  if (!(corner_outside_tolerance_px >= 0.0) || !(min_corner_spread_px >= 0.0)) {
    return fail("corner tolerances must be >= 0");
  }
  if (!positive(max_initial_rms_px)) return fail("max_initial_rms_px must be > 0");
  if (max_initialization_views < 1) return fail("max_initialization_views must be >= 1");
  if (!std::isfinite(pose_covariance_spacing_m)) {
    return fail("pose_covariance_spacing_m must be finite");
  }
  return solver.IsValid(why);
}

RunLogSmootherSummary SmoothRunLog(const RunLog& log, const TargetModel& target,
                                   const std::vector<SmootherCamera>& cameras,
                                   const RunLogSmootherOptions& options,
                                   const TrajectoryConstraints* trajectory) {
  const auto build_start = Clock::now();
  std::string why;
  if (!options.IsValid(&why)) throw InputError("run-log smoother options: " + why);
  if (log.odometry.empty()) throw InputError("run-log smoother: the log has no ODOM messages");
  if (target.tags.empty()) throw InputError("run-log smoother: the target has no tags");
  std::map<std::string, int> camera_index;
  for (size_t i = 0; i < cameras.size(); ++i) {
    if (!cameras[i].intrinsics.IsValid()) {
      throw InputError("run-log smoother: camera '" + cameras[i].id + "' has invalid intrinsics");
    }
    if (!camera_index.emplace(cameras[i].id, static_cast<int>(i)).second) {
      throw InputError("run-log smoother: camera '" + cameras[i].id + "' is listed twice");
    }
  }
  std::map<int, std::array<Eigen::Vector3d, 4>> corners_robot;
  for (const TargetTag& tag : target.tags) corners_robot[tag.id] = target.TagCornersInRobot(tag);

  RunLogSmootherSummary out;
  const auto skip = [&out](size_t detection, const std::string& reason, const std::string& m) {
    out.skipped.push_back({detection, reason, m});
    ++out.skipped_by_reason[reason];
  };

  // Detection groups, checked as the EKF checks them.
  std::vector<Group> groups;
  {
    size_t odom = 0;              // the first ODOM for detections before any
    std::vector<size_t> pending;  // detection indices of the open group
    const auto flush = [&]() {
      if (pending.empty()) return;
      const TargetDetection& first = log.detections[pending.front()];
      const auto it = camera_index.find(first.camera_id);
      if (it == camera_index.end()) {
        for (size_t d : pending) {
          skip(d, "unknown_camera",
               "camera '" + first.camera_id + "' has no intrinsics in the smoother's network");
        }
        pending.clear();
        return;
      }
      const CameraIntrinsics& k = cameras[static_cast<size_t>(it->second)].intrinsics;
      Group g;
      g.camera = it->second;
      g.keyframe_odom = odom;
      std::set<int> tags_seen;
      for (size_t d : pending) {
        const TargetDetection& det = log.detections[d];
        if (corners_robot.count(det.tag_id) == 0) {
          skip(d, "unknown_tag", "tag " + std::to_string(det.tag_id) + " is not on the target");
          continue;
        }
        if (!tags_seen.insert(det.tag_id).second) {
          skip(d, "unknown_tag",
               "tag " + std::to_string(det.tag_id) + " is seen twice by the camera at one time");
          continue;
        }
        bool inside = true;
        for (const Eigen::Vector2d& uv : det.corners_px) {
          inside = inside && uv.allFinite() && k.InImage(uv, -options.corner_outside_tolerance_px);
        }
        if (!inside) {
          skip(d, "corner_outside_image", "a corner is outside the image");
          continue;
        }
        std::string degenerate;
        if (camnet::CornersDegenerate(det.corners_px, options.min_corner_spread_px, &degenerate)) {
          skip(d, "degenerate_corners", degenerate);
          continue;
        }
        g.tags.push_back(d);
      }
      if (!g.tags.empty()) groups.push_back(std::move(g));
      pending.clear();
    };
    for (const RunLog::MessageRef& ref : log.order) {
      if (ref.type != RunLog::MessageType::kDetection) flush();
      if (ref.type == RunLog::MessageType::kOdometry) {
        odom = ref.index;
      } else if (ref.type == RunLog::MessageType::kDetection) {
        const TargetDetection& d = log.detections[ref.index];
        if (!pending.empty()) {
          const TargetDetection& open = log.detections[pending.front()];
          if (d.camera_id != open.camera_id || d.time_s != open.time_s) flush();
        }
        pending.push_back(ref.index);
      }
    }
    flush();
  }

  // Keyframes: the first and last ODOM, every detection group's, and the
  // spacing in between.
  std::vector<Pose2> odometry;
  odometry.reserve(log.odometry.size());
  for (const OdometryReading& o : log.odometry) odometry.push_back(o.pose_odom_robot);
  std::vector<bool> is_keyframe(odometry.size(), false);
  is_keyframe.front() = true;
  is_keyframe.back() = true;
  for (const Group& g : groups) is_keyframe[g.keyframe_odom] = true;
  {
    double travelled = 0.0, turned = 0.0;
    for (size_t k = 1; k < odometry.size(); ++k) {
      const Pose2 step = Between(odometry[k - 1], odometry[k]);
      travelled += step.translation().norm();
      turned += std::abs(step.yaw);
      if (travelled >= options.keyframe_spacing_m || turned >= options.keyframe_spacing_rad) {
        is_keyframe[k] = true;
      }
      if (is_keyframe[k]) travelled = turned = 0.0;
    }
  }
  std::vector<int> keyframe_of(odometry.size(), -1);
  for (size_t k = 0; k < odometry.size(); ++k) {
    if (!is_keyframe[k]) continue;
    keyframe_of[k] = static_cast<int>(out.keyframes.size());
    SmoothedKeyframe kf;
    kf.odometry_index = k;
    kf.time_s = log.odometry[k].time_s;
    kf.initial = odometry[k];
    kf.pose_map_robot = odometry[k];
    out.keyframes.push_back(kf);
  }
  for (Group& g : groups) {
    g.keyframe = keyframe_of[g.keyframe_odom];
    ++out.keyframes[static_cast<size_t>(g.keyframe)].detection_groups;
  }
  const int num_keyframes = static_cast<int>(out.keyframes.size());
  const int target_id = num_keyframes + static_cast<int>(cameras.size());
  const auto camera_id = [num_keyframes](int camera) { return num_keyframes + camera; };

  PoseGraphSmoother graph;
  for (int i = 0; i < num_keyframes; ++i) graph.AddPose2(i, out.keyframes[i].initial);
  // The gauge: the first keyframe is the map frame's definition.
  graph.SetConstant(0);
  graph.AddPose3(target_id, Pose3::Identity());
  graph.SetConstant(target_id);

  // Motion factors.
  const Eigen::Matrix3d floor = options.min_motion_variance * Eigen::Matrix3d::Identity();
  for (int i = 0; i + 1 < num_keyframes; ++i) {
    const RelativeMotion m = ComposeOdometry(
        odometry, out.keyframes[i].odometry_index, out.keyframes[i + 1].odometry_index,
        options.odometry_noise, options.min_increment_variance);
    graph.AddRelativePose2(i, i + 1, m.measurement, (m.covariance + floor).inverse(),
                           options.motion_loss);
    ++out.odometry_factors;
  }
  if (trajectory != nullptr) {
    if (!trajectory->noise.IsValid()) {
      throw InputError("run-log smoother: trajectory alphas must be >= 0 and finite");
    }
    std::vector<double> times;
    for (const OdometryReading& o : log.odometry) times.push_back(o.time_s);
    std::vector<bool> outside;
    const std::vector<Pose2> poses = TrajectoryAt(trajectory->poses, times, &outside);
    out.odometry_outside_trajectory =
        static_cast<int>(std::count(outside.begin(), outside.end(), true));
    for (int i = 0; i + 1 < num_keyframes; ++i) {
      const size_t a = out.keyframes[i].odometry_index, b = out.keyframes[i + 1].odometry_index;
      // Outside the span the trajectory is held at its end: no motion there.
      if (outside[a] || outside[b]) continue;
      const RelativeMotion m =
          ComposeOdometry(poses, a, b, trajectory->noise, options.min_increment_variance);
      graph.AddRelativePose2(i, i + 1, m.measurement, (m.covariance + floor).inverse(),
                             trajectory->loss);
      ++out.trajectory_factors;
    }
  }

  // Cameras: initial values, then their corner factors.
  const std::array<double, 7> target_x = Se3Parameters(Pose3::Identity());
  std::vector<std::vector<const Group*>> groups_of(cameras.size());
  for (const Group& g : groups) groups_of[static_cast<size_t>(g.camera)].push_back(&g);
  // The squared pixel residuals of one tag detection with the camera at
  // 'camera_x' and its keyframe at the odometry or the current solution;
  // false when a corner is behind the camera (Ceres cannot evaluate it).
  const auto residual_sq = [&](size_t c, const Group& g, size_t d, const double* camera_x,
                               bool at_solution, double* sum_sq) {
    const SmoothedKeyframe& kf = out.keyframes[static_cast<size_t>(g.keyframe)];
    const Pose2& r = at_solution ? kf.pose_map_robot : kf.initial;
    const double robot_x[3] = {r.x, r.y, r.yaw};
    const TargetDetection& det = log.detections[d];
    *sum_sq = 0.0;
    for (size_t k = 0; k < 4; ++k) {
      const CornerReprojectionError e(cameras[c].intrinsics, corners_robot.at(det.tag_id)[k],
                                      det.corners_px[k], 1.0);
      double residual[2];
      if (!e(robot_x, camera_x, target_x.data(), residual)) return false;
      *sum_sq += residual[0] * residual[0] + residual[1] * residual[1];
    }
    return true;
  };
  // The fit of groups [first, last) of camera 'c' at 'pose'.
  struct Fit {
    int detections = 0, evaluable = 0;
    double rms_px = 0.0;
  };
  const auto fit_at = [&](size_t c, const Pose3& pose, bool at_solution, size_t first,
                          size_t last) {
    const std::array<double, 7> camera_x = Se3Parameters(pose);
    Fit fit;
    double sum = 0.0;
    for (size_t i = first; i < last; ++i) {
      for (size_t d : groups_of[c][i]->tags) {
        ++fit.detections;
        double sq = 0.0;
        if (!residual_sq(c, *groups_of[c][i], d, camera_x.data(), at_solution, &sq)) continue;
        ++fit.evaluable;
        sum += sq;
      }
    }
    fit.rms_px = fit.evaluable > 0 ? std::sqrt(sum / (4.0 * fit.evaluable)) : 0.0;
    return fit;
  };
  // PnP (camnet/pose_solver.h) over a window of consecutive detection groups
  // at their odometry keyframes: the odometry is locally consistent, but not
  // over the passes of a camera the robot revisits after metres of drift.
  const auto pnp = [&](size_t c, std::string* message) -> std::optional<Pose3> {
    const std::vector<const Group*>& gs = groups_of[c];
    const size_t window = static_cast<size_t>(options.max_initialization_views);
    *message = "no detections";
    for (size_t first = 0; first < gs.size(); first += window) {
      const size_t last = std::min(gs.size(), first + window);
      std::vector<Eigen::Vector3d> points;
      std::vector<Eigen::Vector2d> pixels;
      std::vector<Pose3> guesses;
      for (size_t v = first; v < last; ++v) {
        const Pose3 map_robot =
            Pose3FromPose2(out.keyframes[static_cast<size_t>(gs[v]->keyframe)].initial);
        for (size_t d : gs[v]->tags) {
          const TargetDetection& det = log.detections[d];
          const TargetTag* tag = target.FindTag(det.tag_id);
          for (size_t k = 0; k < 4; ++k) {
            points.push_back(map_robot * corners_robot.at(det.tag_id)[k]);
            pixels.push_back(det.corners_px[k]);
          }
          for (const Pose3& camera_tag :
               camnet::TagPoseGuesses(cameras[c].intrinsics, det.corners_px, tag->size_m)) {
            guesses.push_back(map_robot * tag->pose_robot_tag * camera_tag.inverse());
          }
        }
      }
      // Above the floor: the mirror solution of a tag seen from above is below it.
      const camnet::PoseSolution s = camnet::SolveCameraPose(
          cameras[c].intrinsics, points, pixels, options.pixel_noise_stddev_px, guesses, {},
          [](const Pose3& map_camera) { return map_camera.translation().z() > 0.0; });
      if (!s.converged) {
        *message = s.message;
        continue;
      }
      const Fit fit = fit_at(c, s.pose_frame_camera, false, first, last);
      if (fit.evaluable < fit.detections || fit.rms_px > options.max_initial_rms_px) {
        *message = "the solution reprojects at " + std::to_string(fit.rms_px) + " px rms";
        continue;
      }
      return s.pose_frame_camera;
    }
    return std::nullopt;
  };

  // Detections that cannot be evaluated at the initial values wait for the
  // first solve (camera, group, detection).
  struct Deferred {
    size_t camera;
    const Group* group;
    size_t detection;
  };
  std::vector<Deferred> deferred;
  const auto add_corners = [&](size_t c, const Group& g, size_t d) {
    const TargetDetection& det = log.detections[d];
    for (size_t k = 0; k < 4; ++k) {
      graph.AddCornerObservation(g.keyframe, camera_id(static_cast<int>(c)), target_id,
                                 cameras[c].intrinsics, corners_robot.at(det.tag_id)[k],
                                 det.corners_px[k], options.pixel_noise_stddev_px,
                                 options.corner_loss);
      ++out.corner_factors;
    }
  };
  for (size_t c = 0; c < cameras.size(); ++c) {
    SmoothedCamera sc;
    sc.id = cameras[c].id;
    const std::vector<const Group*>& gs = groups_of[c];
    if (gs.empty()) {
      sc.initialization = "no usable detections";
      out.cameras.push_back(sc);
      continue;
    }
    std::optional<Pose3> initial;
    if (cameras[c].initial_pose_map_camera.has_value()) {
      const Pose3& given = *cameras[c].initial_pose_map_camera;
      if (!IsFinite(given)) {
        throw InputError("run-log smoother: camera '" + sc.id + "' has a non-finite initial pose");
      }
      const Fit fit = fit_at(c, given, false, 0, gs.size());
      if (2 * fit.evaluable < fit.detections) {
        sc.initialization = "pnp (the given estimate has " +
                            std::to_string(fit.detections - fit.evaluable) + " of " +
                            std::to_string(fit.detections) +
                            " detections behind the camera at the odometry)";
      } else if (fit.rms_px > options.max_initial_rms_px) {
        sc.initialization = "pnp (the given estimate reprojects at " + std::to_string(fit.rms_px) +
                            " px rms at the odometry)";
      } else {
        initial = given;
        sc.initialization = "given";
      }
    }
    if (!initial.has_value()) {
      std::string message;
      initial = pnp(c, &message);
      if (!initial.has_value()) {
        sc.initialization = "no initial pose (PnP: " + message + ")";
      } else if (sc.initialization.empty()) {
        sc.initialization = "pnp";
      }
    }
    if (!initial.has_value()) {
      for (const Group* g : gs) {
        for (size_t d : g->tags) skip(d, "camera_not_initialized", sc.initialization);
      }
      out.cameras.push_back(sc);
      continue;
    }
    sc.estimated = true;
    sc.pose_map_camera = *initial;
    sc.initial_rms_px = fit_at(c, *initial, false, 0, gs.size()).rms_px;
    graph.AddPose3(camera_id(static_cast<int>(c)), *initial);
    const std::array<double, 7> camera_x = Se3Parameters(*initial);
    for (const Group* g : gs) {
      for (size_t d : g->tags) {
        double sq = 0.0;
        if (residual_sq(c, *g, d, camera_x.data(), false, &sq)) {
          add_corners(c, *g, d);
          ++sc.detections;
        } else {
          deferred.push_back({c, g, d});
        }
      }
    }
    out.cameras.push_back(sc);
  }
  out.build_time_s = SecondsSince(build_start);

  const auto read_solution = [&]() {
    for (int i = 0; i < num_keyframes; ++i) out.keyframes[i].pose_map_robot = graph.pose2(i);
    for (size_t c = 0; c < cameras.size(); ++c) {
      if (out.cameras[c].estimated) {
        out.cameras[c].pose_map_camera = graph.pose3(camera_id(static_cast<int>(c)));
      }
    }
  };
  out.solve = graph.Solve(options.solver);
  out.stages = 1;
  read_solution();
  if (!deferred.empty() && out.solve.usable) {
    // Second stage: the deferred detections that the solution can evaluate.
    int added = 0;
    for (const Deferred& w : deferred) {
      SmoothedCamera& sc = out.cameras[w.camera];
      const std::array<double, 7> camera_x = Se3Parameters(sc.pose_map_camera);
      double sq = 0.0;
      if (residual_sq(w.camera, *w.group, w.detection, camera_x.data(), true, &sq)) {
        add_corners(w.camera, *w.group, w.detection);
        ++sc.detections;
        ++added;
      } else {
        skip(w.detection, "behind_camera",
             "camera '" + sc.id + "': a corner lies behind the camera at the solution");
      }
    }
    if (added > 0) {
      const SmootherSummary first = out.solve;
      out.solve = graph.Solve(options.solver);
      out.solve.initial_cost = first.initial_cost;
      out.solve.iterations += first.iterations;
      out.solve.solve_time_s += first.solve_time_s;
      out.stages = 2;
      read_solution();
    }
  } else {
    for (const Deferred& w : deferred) {
      skip(w.detection, "behind_camera",
           "camera '" + out.cameras[w.camera].id + "': a corner lies behind the camera");
    }
  }
  for (size_t c = 0; c < cameras.size(); ++c) {
    SmoothedCamera& sc = out.cameras[c];
    if (sc.estimated) {
      sc.final_rms_px = fit_at(c, sc.pose_map_camera, true, 0, groups_of[c].size()).rms_px;
    }
  }
  const int residuals =
      2 * out.corner_factors + 3 * (out.odometry_factors + out.trajectory_factors);
  if (residuals > out.solve.num_parameters) {
    out.cost_per_dof = out.solve.final_cost / (residuals - out.solve.num_parameters);
  }
  if (!options.compute_covariances) return out;
  if (!out.solve.usable) {
    out.covariance_message = "no covariances: the solve failed (" + out.solve.message + ")";
    return out;
  }

  // Marginals.
  const auto covariance_start = Clock::now();
  std::vector<int> ids;
  for (size_t c = 0; c < cameras.size(); ++c) {
    if (out.cameras[c].estimated) ids.push_back(camera_id(static_cast<int>(c)));
  }
  if (options.pose_covariance_spacing_m > 0.0) {
    double travelled = 0.0;
    for (int i = 1; i < num_keyframes; ++i) {
      travelled +=
          Between(out.keyframes[i - 1].initial, out.keyframes[i].initial).translation().norm();
      if (travelled >= options.pose_covariance_spacing_m || i + 1 == num_keyframes) {
        ids.push_back(i);
        travelled = 0.0;
      }
    }
  }
  std::map<int, Eigen::MatrixXd> covariances;
  std::string error;
  out.covariances_computed = graph.ComputeCovariances(ids, &covariances, &error);
  out.covariance_time_s = SecondsSince(covariance_start);
  if (!out.covariances_computed) {
    out.covariance_message = error;
    return out;
  }
  for (const auto& [id, cov] : covariances) {
    if (id < num_keyframes) {
      out.keyframes[static_cast<size_t>(id)].covariance = Eigen::Matrix3d(cov);
    } else {
      SmoothedCamera& sc = out.cameras[static_cast<size_t>(id - num_keyframes)];
      sc.covariance = TangentToRightPerturbation(sc.pose_map_camera, Matrix6d(cov));
    }
  }
  return out;
}

}  // namespace sightline::smoother
