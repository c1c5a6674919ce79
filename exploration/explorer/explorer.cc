#include "exploration/explorer/explorer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <tuple>
#include <utility>

#include "estimation/geometry/error.h"

namespace sightline::exploration {

namespace {
camnet::CameraNetworkEkfOptions EkfOptionsFor(const ExplorerOptions& o) {
  camnet::CameraNetworkEkfOptions e = o.ekf;
  if (o.ekf_motion == ExplorerOptions::EkfMotion::kRbpfCorrected) {
    for (size_t i = 0; i < 4; ++i) e.odometry_noise.alphas[i] = o.corrected_motion_alphas[i];
  }
  if (o.ekf_motion == ExplorerOptions::EkfMotion::kRbpfFix) {
    // Predicted paths get the fixes the real filter gets (one per RBPF
    // update, at the floor: the particles' future spread is not known).
    e.predicted_fix_spacing_m = o.rbpf.linear_update_m;
    e.predicted_fix_stddev_m = o.rbpf_fix_floor_m;
    e.predicted_fix_stddev_rad = o.rbpf_fix_floor_rad;
  }
  return e;
}
}  // namespace

void ConfigureForWorld(const World& world, ExplorerOptions* o) {
  o->ekf.pixel_noise_stddev_px = world.pixel_noise_stddev_px;
  o->ekf.odometry_noise = world.odometry_noise;
  o->costmap.robot_radius_m = world.robot_radius_m + 0.05;
  o->recovery_robot_radius_m = world.robot_radius_m;
}

std::vector<camnet::NetworkCamera> NetworkCamerasOf(const World& world) {
  std::vector<camnet::NetworkCamera> cameras;
  for (const CameraSpec& c : world.cameras) {
    camnet::NetworkCamera n;
    n.id = c.id;
    n.intrinsics = c.intrinsics;
    n.max_detection_range_m = c.max_detection_range_m;
    cameras.push_back(n);
  }
  return cameras;
}

Explorer::Explorer(const ExplorerOptions& options, const TargetModel& target,
                   const std::vector<camnet::NetworkCamera>& cameras,
                   const Pose2& initial_pose_map_robot, uint64_t seed)
    : options_(options),
      rbpf_(options_.rbpf, MixSeed(seed ^ 0x7262u)),
      ekf_(EkfOptionsFor(options_), target, cameras, initial_pose_map_robot),
      strategy_(MakeStrategy(options_.strategy_name, options_.strategy)),
      unreachable_(options_.unreachable_radius_m),
      rng_(MixSeed(seed ^ 0x6578u)),
      start_(initial_pose_map_robot),
      last_odometry_(initial_pose_map_robot),
      last_ekf_motion_(initial_pose_map_robot) {
  for (const TargetTag& tag : target.tags) target_corners_[tag.id] = target.TagCornersInRobot(tag);
  if (!(options_.rbpf_fix_floor_m > 0.0) || !(options_.rbpf_fix_floor_rad > 0.0) ||
      !std::isfinite(options_.rbpf_fix_floor_m) || !std::isfinite(options_.rbpf_fix_floor_rad)) {
    throw InputError("explorer options: rbpf_fix_floor_m and rbpf_fix_floor_rad must be > 0");
  }
  if (!(options_.camera_fix_inflation > 0.0) || !std::isfinite(options_.camera_fix_inflation) ||
      !(options_.camera_fix_gate_chi2 > 0.0)) {
    throw InputError("explorer options: camera_fix_inflation and camera_fix_gate_chi2 must be > 0");
  }
}

void Explorer::AddOdometry(const OdometryReading& odometry) {
  FlushDetections();
  if (!odometry.pose_odom_robot.IsFinite()) {
    throw InputError("odometry at t=" + std::to_string(odometry.time_s) + ": non-finite pose");
  }
  const Pose2 previous_odometry = last_odometry_;
  last_odometry_ = odometry.pose_odom_robot;
  if (options_.ekf_motion == ExplorerOptions::EkfMotion::kRbpfCorrected) {
    const Pose2 now = rbpf_.initialized() ? EstimatedPose() : last_odometry_;
    if (have_odometry_) ekf_.Predict(last_ekf_motion_, now);
    last_ekf_motion_ = now;
  } else if (have_odometry_) {
    ekf_.Predict(previous_odometry, last_odometry_);
  }
  have_odometry_ = true;
}

void Explorer::AddScan(const LaserScan& scan) {
  FlushDetections();
  const rbpf::UpdateReport r = rbpf_.AddScan(scan);
  if (r.updated && options_.ekf_motion == ExplorerOptions::EkfMotion::kRbpfFix) FixEkfPose();
}

void Explorer::FixEkfPose() {
  // The particles' weighted mean and covariance at the update, moved by the
  // odometry since (the EKF's time is the last odometry reading).
  Eigen::Matrix3d cov;
  const Pose2 at_update = rbpf_.PoseMean(&cov);
  const double fm = options_.rbpf_fix_floor_m, fr = options_.rbpf_fix_floor_rad;
  cov(0, 0) += fm * fm;
  cov(1, 1) += fm * fm;
  cov(2, 2) += fr * fr;
  ekf_.UpdateRobotPose(at_update * Between(rbpf_.last_update_odometry(), last_odometry_), cov);
  ekf_pose_fixes_.push_back(
      {rbpf_.last_update_time_s(), rbpf_.last_update_odometry(), at_update, cov});
}

void Explorer::AddDetection(const TargetDetection& d) {
  if (pending_.EndedBy(d)) FlushDetections();
  pending_.Add(d);
}

void Explorer::FlushDetections() {
  if (pending_.tags.empty()) return;
  // The camera as it was before this detection: its fix of the RBPF must not
  // contain the detection twice.
  const bool was_mapped = options_.camera_fixes_rbpf && ekf_.IsMapped(pending_.camera_id);
  Pose3 camera_pose;
  camnet::Matrix6d camera_cov;
  if (was_mapped) {
    camera_pose = ekf_.camera_pose(pending_.camera_id);
    camera_cov = ekf_.camera_covariance(pending_.camera_id);
  }
  const camnet::UpdateReport r = ekf_.Update(pending_.camera_id, pending_.tags);
  ++outcomes_[camnet::OutcomeName(r.outcome)];
  if (was_mapped && r.outcome == camnet::DetectionOutcome::kUpdated && rbpf_.initialized()) {
    FixRbpfFromCamera(camera_pose, camera_cov);
  }
  pending_.tags.clear();
}

void Explorer::FixRbpfFromCamera(const Pose3& camera_pose, const camnet::Matrix6d& camera_cov) {
  // Only the tags the EKF would use (known ids); it accepted the group.
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector2d> pixels;
  for (const camnet::TagObservation& t : pending_.tags) {
    const auto corners = target_corners_.find(t.tag_id);
    if (corners == target_corners_.end()) continue;
    for (size_t c = 0; c < 4; ++c) {
      points.push_back(corners->second[c]);
      pixels.push_back(t.corners_px[c]);
    }
  }
  const camnet::NetworkCamera* camera = nullptr;
  for (const camnet::NetworkCamera& c : ekf_.network()) {
    if (c.id == pending_.camera_id) camera = &c;
  }
  if (points.empty() || camera == nullptr) return;
  Eigen::Matrix3d rbpf_cov;
  const Pose2 rbpf_pose =
      rbpf_.PoseMean(&rbpf_cov) * Between(rbpf_.last_update_odometry(), last_odometry_);
  camnet::ImpliedRobotPose implied;
  if (!camnet::RobotPoseFromCamera(camera_pose, camera_cov, camera->intrinsics, points, pixels,
                                   options_.ekf.pixel_noise_stddev_px, rbpf_pose, &implied,
                                   nullptr)) {
    return;
  }
  // Gate against the particles (their spread plus the fix's covariance).
  const Pose2& z = implied.pose_map_robot;
  const Eigen::Vector3d d(z.x - rbpf_pose.x, z.y - rbpf_pose.y,
                          NormalizeAngle(z.yaw - rbpf_pose.yaw));
  const Eigen::Matrix3d r = options_.camera_fix_inflation * implied.covariance;
  if (!(d.dot((r + rbpf_cov).ldlt().solve(d)) <= options_.camera_fix_gate_chi2)) return;
  rbpf_.AddPoseFix(z, r, last_odometry_, pending_.camera_id);
  camera_fixes_.push_back({pending_.time_s, pending_.camera_id, z, implied.covariance});
}

Pose2 Explorer::EstimatedPose() const {
  if (!rbpf_.initialized()) return last_odometry_;
  const rbpf::Particle& best = rbpf_.particles()[static_cast<size_t>(rbpf_.BestParticleIndex())];
  return best.pose * Between(rbpf_.last_update_odometry(), last_odometry_);
}

const grid::OccupancyGrid& Explorer::BestMap() const {
  if (!rbpf_.initialized()) throw InputError("the explorer has no scan yet: no map");
  return rbpf_.particles()[static_cast<size_t>(rbpf_.BestParticleIndex())].map;
}

void Explorer::ReportUnreachable(const Eigen::Vector2d& goal) { unreachable_.Add(goal); }

Decision Explorer::Decide() {
  const auto t0 = std::chrono::steady_clock::now();
  FlushDetections();
  ++decisions_;
  Decision decision;
  if (!rbpf_.initialized()) {
    decision.done = true;
    decision.reason = "no laser scan received yet";
    return decision;
  }
  const int best = rbpf_.BestParticleIndex();
  const grid::OccupancyGrid& map = rbpf_.particles()[static_cast<size_t>(best)].map;
  ExplorationState state;
  state.map = &map;
  state.robot = EstimatedPose();
  state.start = start_;
  for (const rbpf::TrajectoryNode& n : rbpf_.Trajectory(best)) state.trajectory.push_back(n.pose);
  for (const std::string& id : ekf_.MappedCameraIds()) {
    MappedCameraView v;
    v.id = id;
    v.pose_map_camera = ekf_.camera_pose(id);
    v.detections = ekf_.num_detections(id);
    for (const camnet::NetworkCamera& c : ekf_.network()) {
      if (c.id == id) v.max_range_m = c.max_detection_range_m;
    }
    state.cameras.push_back(v);
  }
  // The planning grid for a robot of 'radius_m' on today's map, and the
  // cost field from the robot over it. Throws InputError.
  const auto plan_with_radius = [&](double radius_m) {
    planning::CostMapOptions o = options_.costmap;
    o.robot_radius_m = radius_m;
    auto c = std::make_unique<planning::CostMap>(map, o);
    auto f = std::make_unique<planning::CostField>(*c, state.robot.translation());
    return std::make_pair(std::move(c), std::move(f));
  };
  std::unique_ptr<planning::CostMap> costmap;
  std::unique_ptr<planning::CostField> field;
  std::string planning_note;
  bool below_radius = false;
  try {
    std::tie(costmap, field) = plan_with_radius(options_.costmap.robot_radius_m);
    // The robot may stand inside the inflation margin (the map grew a wall
    // next to it, or the estimate moved): planned with the margin, it would
    // be boxed in. Then this whole decision (costmap, frontiers, every
    // candidate's path and cost) is planned with the bare robot radius, so
    // the robot can get out; the next decision has the margin again
    // (move_base's recovery similarly clears the costmap).
    // If the estimate puts the robot closer to a wall than its own radius
    // (a wall mapped a few centimetres off), half the radius gets it out;
    // such a decision is marked (Decision::below_robot_radius).
    const double bare = options_.recovery_robot_radius_m;
    const auto boxed = [&](const planning::CostMap& c, const planning::CostField& f) {
      return !c.Traversable(c.WorldToCell(state.robot.translation())) ||
             f.cells_reached() < options_.min_cells_reached;
    };
    if (bare > 0.0 && bare < options_.costmap.robot_radius_m && boxed(*costmap, *field)) {
      for (const double radius : {bare, 0.5 * bare}) {
        auto [c, f] = plan_with_radius(radius);
        if (f->cells_reached() > field->cells_reached()) {
          const bool lethal =
              !costmap->Traversable(costmap->WorldToCell(state.robot.translation()));
          costmap = std::move(c);
          field = std::move(f);
          below_radius = radius < bare;
          planning_note = std::string(" (planned with ") +
                          (below_radius ? "half the robot radius" : "the bare robot radius") +
                          (lethal ? ": the robot stood inside the margin)"
                                  : ": the margin left the robot almost no room)");
        }
        if (!boxed(*costmap, *field)) break;
      }
    }
  } catch (const InputError& e) {
    decision.done = true;
    decision.reason = std::string("cannot plan on the map: ") + e.what();
    return decision;
  }
  state.costmap = costmap.get();
  state.field = field.get();
  state.frontiers = planning::FindFrontiers(map, *costmap, options_.frontiers);

  DecisionContext ctx;
  ctx.state = &state;
  ctx.candidates = GenerateCandidates(state, options_.candidates, &unreachable_);
  // Unknown space behind a passage narrower than the margin (a door seen
  // from the corridor, a room seen through a gap) has frontiers but no
  // path with the margin. When no frontier is reachable, the decision is
  // planned with the bare robot radius before exploration is declared
  // over: the robot fits where the margin does not.
  const double bare = options_.recovery_robot_radius_m;
  const auto has_exploration = [](const std::vector<CandidateAction>& c) {
    return std::any_of(c.begin(), c.end(),
                       [](const CandidateAction& a) { return a.kind == ActionKind::kExploration; });
  };
  if (planning_note.empty() && bare > 0.0 && bare < options_.costmap.robot_radius_m &&
      !state.frontiers.empty() && !has_exploration(ctx.candidates)) {
    try {
      auto [c, f] = plan_with_radius(bare);
      ExplorationState bare_state = state;
      bare_state.costmap = c.get();
      bare_state.field = f.get();
      bare_state.frontiers = planning::FindFrontiers(map, *c, options_.frontiers);
      std::vector<CandidateAction> bare_candidates =
          GenerateCandidates(bare_state, options_.candidates, &unreachable_);
      if (has_exploration(bare_candidates)) {
        costmap = std::move(c);
        field = std::move(f);
        state = std::move(bare_state);
        ctx.candidates = std::move(bare_candidates);
        planning_note =
            " (planned with the bare robot radius: no frontier was reachable with the margin)";
      }
    } catch (const InputError&) {
      // Keep the plan with the margin.
    }
  }
  ctx.beliefs = {&rbpf_, &ekf_};
  ctx.ekf = &ekf_;
  ctx.rng = rng_.Fork(static_cast<uint64_t>(decisions_));
  // No action at all, not even back to the start (offered whenever it is
  // reachable and not where the robot is): the robot is boxed in.
  const bool boxed_in = ctx.candidates.empty() && options_.candidates.origin &&
                        (state.robot.translation() - start_.translation()).norm() >=
                            options_.candidates.min_goal_distance_m;
  decision = strategy_->Decide(ctx);
  decision.reason += planning_note;
  decision.below_robot_radius = below_radius;
  if (decision.done && boxed_in) {
    decision.stuck = true;
    decision.reason =
        "boxed in: no action reachable from the robot, not even the start (the cost "
        "field reaches " +
        std::to_string(field->cells_reached()) + " planning cells)" + planning_note;
  }
  decision.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return decision;
}

camnet::CameraNetworkEkf ReplayCameraEkf(const ExplorerOptions& options, const TargetModel& target,
                                         const std::vector<camnet::NetworkCamera>& cameras,
                                         const Pose2& initial_pose_map_robot, const RunLog& log,
                                         const std::vector<EkfPoseFix>& fixes, double until_s) {
  if (options.ekf_motion != ExplorerOptions::EkfMotion::kRbpfFix) {
    throw InputError("camera EKF replay: only the kRbpfFix motion input can be replayed");
  }
  camnet::CameraNetworkEkf ekf(EkfOptionsFor(options), target, cameras, initial_pose_map_robot);
  size_t next_fix = 0;
  bool have_odometry = false;
  Pose2 odometry = initial_pose_map_robot;
  PendingDetections group;
  const auto flush = [&] {
    if (!group.tags.empty()) ekf.Update(group.camera_id, group.tags);
    group.tags.clear();
  };
  for (const RunLog::MessageRef& ref : log.order) {
    double time_s = 0.0;
    if (ref.type == RunLog::MessageType::kOdometry) {
      time_s = log.odometry[ref.index].time_s;
    } else if (ref.type == RunLog::MessageType::kLaser) {
      time_s = log.scans[ref.index].time_s;
    } else if (ref.type == RunLog::MessageType::kDetection) {
      time_s = log.detections[ref.index].time_s;
    } else {
      continue;
    }
    if (time_s > until_s) break;
    if (ref.type == RunLog::MessageType::kOdometry) {
      flush();
      const Pose2 previous = odometry;
      odometry = log.odometry[ref.index].pose_odom_robot;
      if (have_odometry) ekf.Predict(previous, odometry);
      have_odometry = true;
    } else if (ref.type == RunLog::MessageType::kLaser) {
      flush();
      if (next_fix < fixes.size() && fixes[next_fix].time_s == time_s) {
        const EkfPoseFix& f = fixes[next_fix++];
        ekf.UpdateRobotPose(f.pose_map_robot * Between(f.odometry, odometry), f.covariance);
      }
    } else {
      const TargetDetection& d = log.detections[ref.index];
      if (group.EndedBy(d)) flush();
      group.Add(d);
    }
    if (next_fix < fixes.size() && fixes[next_fix].time_s < time_s) {
      throw InputError("camera EKF replay: the fix at t=" + std::to_string(fixes[next_fix].time_s) +
                       " s matches no scan of the log");
    }
  }
  flush();
  return ekf;
}

}  // namespace sightline::exploration
