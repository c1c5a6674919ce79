#include "exploration/explorer/exploration_loop.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <limits>
#include <map>

#include "estimation/camnet/chi_square.h"
#include "estimation/geometry/error.h"
#include "estimation/geometry/pose3.h"
#include "estimation/geometry/statistics.h"

namespace sightline::exploration {

namespace {

// Feeds the log messages from 'next' on to the explorer.
void Feed(const RunLog& log, size_t* next, Explorer* explorer) {
  for (; *next < log.order.size(); ++*next) {
    const RunLog::MessageRef& ref = log.order[*next];
    switch (ref.type) {
      case RunLog::MessageType::kOdometry:
        explorer->AddOdometry(log.odometry[ref.index]);
        break;
      case RunLog::MessageType::kLaser:
        explorer->AddScan(log.scans[ref.index]);
        break;
      case RunLog::MessageType::kDetection:
        explorer->AddDetection(log.detections[ref.index]);
        break;
      case RunLog::MessageType::kImage:
      case RunLog::MessageType::kTruePose:
        break;
    }
  }
}

// Drives back along the robot's true path (the run log's ground truth, as a
// controller retracing its odometry would) for up to 'distance_m'; returns
// the distance driven. A refused segment ends the retreat where it stopped.
// '*cursor' is where along the log the previous retreat ended (npos: none
// since the robot last got somewhere): a second retreat in a row goes on
// back from there instead of retracing the first one into the pocket.
double Retreat(double distance_m, sim::Simulator* sim, size_t* cursor) {
  const std::vector<TruePose>& truth = sim->log().true_poses;
  std::vector<Waypoint> back;
  std::vector<size_t> at;  // the log index of each of 'back'
  double along = 0.0;
  Eigen::Vector2d last = sim->true_pose().translation();
  size_t i = std::min(*cursor, truth.size());
  while (i > 0 && along < distance_m) {
    --i;
    const Eigen::Vector2d p = truth[i].pose_map_robot.translation();
    const double step = (p - last).norm();
    if (step < 0.2) continue;
    along += step;
    last = p;
    back.push_back({p, std::nullopt});
    at.push_back(i);
  }
  // The next retreat goes on from the last place this one reached (not from
  // where its list ended: a refused retreat did not get there).
  if (back.empty()) *cursor = i;
  const double before = sim->distance_travelled_m();
  try {
    for (size_t k = 0; k < back.size(); ++k) {
      sim->DriveToWaypoint(back[k], k, back.size());
      *cursor = at[k];
    }
  } catch (const InputError&) {
    // What was driven stays.
  }
  return sim->distance_travelled_m() - before;
}

}  // namespace

std::vector<Pose2> PathWaypoints(const std::vector<Pose2>& poses, double max_length_m,
                                 double tolerance_m, double max_spacing_m) {
  std::vector<Pose2> out;
  if (poses.size() < 2) return out;
  // The first max_length_m of the path, cut at a pose.
  std::vector<Eigen::Vector2d> p{poses.front().translation()};
  double along = 0.0;
  for (size_t k = 1; k < poses.size() && (k == 1 || along < max_length_m); ++k) {
    along += (poses[k].translation() - poses[k - 1].translation()).norm();
    p.push_back(poses[k].translation());
  }
  // Greedy: extend each chord while every path point it skips stays within
  // the tolerance of it and it is at most max_spacing_m long.
  size_t anchor = 0;
  while (anchor + 1 < p.size()) {
    size_t end = anchor + 1;
    for (size_t k = anchor + 2; k < p.size(); ++k) {
      const Eigen::Vector2d d = p[k] - p[anchor];
      const double len = d.norm();
      bool ok = len > 0.0 && len <= max_spacing_m;
      for (size_t j = anchor + 1; j < k && ok; ++j) {
        const Eigen::Vector2d v = p[j] - p[anchor];
        const double t = std::clamp(v.dot(d) / (len * len), 0.0, 1.0);
        ok = (v - t * d).norm() <= tolerance_m;
      }
      if (!ok) break;
      end = k;
    }
    out.push_back(poses[end]);
    anchor = end;
  }
  return out;
}

void FollowPlan(const std::vector<Pose2>& plan, bool final_yaw,
                const std::function<Pose2()>& estimate, sim::Simulator* sim) {
  for (size_t i = 0; i < plan.size(); ++i) {
    const Pose2 correction = sim->true_pose() * estimate().Inverse();
    Waypoint w{(correction * plan[i]).translation(), std::nullopt};
    if (final_yaw && i + 1 == plan.size()) w.yaw_rad = (correction * plan[i]).yaw;
    sim->DriveToWaypoint(w, i, plan.size());
  }
}

TruthScorer::TruthScorer(const World& world) : world_(world) {
  const OccupancyMap& m = world.map;
  if (m.empty()) throw InputError("world '" + world.name + "': empty map");
  reachable_.assign(static_cast<size_t>(m.width()) * static_cast<size_t>(m.height()), 0);
  const CellIndex start = m.geometry().WorldToCell(world.start_pose_map_robot.translation());
  if (!m.geometry().Contains(start) || !m.IsFree(start)) return;
  std::deque<CellIndex> open{start};
  reachable_[m.geometry().Index(start)] = 1;
  size_t count = 1;
  while (!open.empty()) {
    const CellIndex c = open.front();
    open.pop_front();
    const CellIndex next[4] = {{c.x + 1, c.y}, {c.x - 1, c.y}, {c.x, c.y + 1}, {c.x, c.y - 1}};
    for (const CellIndex& n : next) {
      if (!m.geometry().Contains(n) || !m.IsFree(n)) continue;
      uint8_t& r = reachable_[m.geometry().Index(n)];
      if (r != 0) continue;
      r = 1;
      ++count;
      open.push_back(n);
    }
  }
  reachable_area_m2_ = static_cast<double>(count) * m.geometry().CellArea();
}

void TruthScorer::ScoreMap(const grid::OccupancyGrid& map, GroundTruthScore* s) const {
  s->reachable_area_m2 = reachable_area_m2_;
  const OccupancyMap& truth = world_.map;
  const GridGeometry& g = truth.geometry();
  size_t explored = 0, observed = 0;
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      const CellIndex c{x, y};
      if (reachable_[g.Index(c)] == 0) continue;
      const CellIndex e = map.WorldToCell(g.CellCenter(c));
      if (!map.IsKnown(e)) continue;
      ++observed;
      explored += map.IsFree(e) ? 1 : 0;
    }
  }
  s->explored_area_m2 = static_cast<double>(explored) * g.CellArea();
  s->explored_fraction = reachable_area_m2_ > 0 ? s->explored_area_m2 / reachable_area_m2_ : 0.0;
  s->observed_fraction = reachable_area_m2_ > 0
                             ? static_cast<double>(observed) * g.CellArea() / reachable_area_m2_
                             : 0.0;
  // Map error: known cells the estimate classifies against the truth (an
  // occupied estimate is right within one true cell of a true wall).
  CellIndex lo, hi;
  size_t classified = 0, wrong = 0;
  if (map.Bounds(&lo, &hi)) {
    for (int y = lo.y; y <= hi.y; ++y) {
      for (int x = lo.x; x <= hi.x; ++x) {
        const CellIndex e{x, y};
        const bool occ = map.IsOccupied(e), fr = map.IsFree(e);
        if (!occ && !fr) continue;
        const CellIndex t = g.WorldToCell(map.CellCenter(e));
        if (!g.Contains(t)) {
          ++classified;
          ++wrong;  // the estimate claims space outside the building
          continue;
        }
        ++classified;
        if (fr) {
          wrong += truth.IsOccupied(t) ? 1 : 0;
        } else {
          bool near_wall = false;
          for (int dy = -1; dy <= 1 && !near_wall; ++dy)
            for (int dx = -1; dx <= 1 && !near_wall; ++dx) {
              const CellIndex n{t.x + dx, t.y + dy};
              near_wall = g.Contains(n) && truth.IsOccupied(n);
            }
          wrong += near_wall ? 0 : 1;
        }
      }
    }
  }
  s->known_cells = static_cast<int>(classified);
  s->map_error = classified > 0 ? static_cast<double>(wrong) / classified : 0.0;
}

void TruthScorer::ScoreCameraPoses(const std::map<std::string, Pose3>& cameras,
                                   GroundTruthScore* s) const {
  std::vector<double> et, er;
  for (const auto& [id, p] : cameras) {
    const CameraSpec* spec = world_.FindCamera(id);
    if (spec == nullptr) continue;
    et.push_back((p.translation() - spec->pose_map_camera.translation()).norm());
    er.push_back(RotationAngleBetween(p.linear(), spec->pose_map_camera.linear()));
  }
  s->cameras_mapped = static_cast<int>(et.size());
  s->camera_median_error_m = Median(et);
  s->camera_median_error_rad = Median(er);
}

void TruthScorer::ScoreCameras(const camnet::CameraNetworkEkf& ekf, GroundTruthScore* s) const {
  std::map<std::string, Pose3> estimated, true_cameras;
  s->cameras_inside_95 = 0;
  const double inside_95 = camnet::ChiSquareQuantile(0.95, 6);
  for (const std::string& id : ekf.MappedCameraIds()) {
    const CameraSpec* spec = world_.FindCamera(id);
    if (spec == nullptr) continue;
    estimated[id] = ekf.camera_pose(id);
    true_cameras[id] = spec->pose_map_camera;
    s->cameras_inside_95 += ekf.CameraNees(id, spec->pose_map_camera) < inside_95 ? 1 : 0;
  }
  ScoreCameraPoses(estimated, s);
  if (!true_cameras.empty()) {
    int dof = 0;
    const double nees = ekf.CameraMapNees(true_cameras, &dof);
    s->camera_nees_per_dof = dof > 0 ? nees / dof : 0.0;
  }
}

GroundTruthScore TruthScorer::Score(const Explorer& explorer, const Pose2& true_pose) const {
  GroundTruthScore s;
  s.reachable_area_m2 = reachable_area_m2_;
  if (explorer.rbpf().initialized()) ScoreMap(explorer.BestMap(), &s);
  const Pose2 est = explorer.EstimatedPose();
  s.pose_error_m = (est.translation() - true_pose.translation()).norm();
  s.pose_error_rad = std::abs(NormalizeAngle(est.yaw - true_pose.yaw));
  ScoreCameras(explorer.ekf(), &s);
  return s;
}

LoopResult RunExploration(const World& world, sim::Simulator* sim, Explorer* explorer,
                          const LoopOptions& options) {
  LoopResult result;
  const TruthScorer scorer(world);
  size_t next = 0;
  // Look around first: three turns of 120 degrees.
  const Pose2 p0 = sim->true_pose();
  std::vector<Waypoint> spin;
  for (int k = 1; k <= 3; ++k) {
    spin.push_back({p0.translation(), NormalizeAngle(p0.yaw + k * 2.0 * M_PI / 3.0)});
  }
  sim->DrivePath(spin);
  Feed(sim->log(), &next, explorer);

  int failures = 0;
  size_t retreat_cursor = std::numeric_limits<size_t>::max();
  while (true) {
    if (options.stop != nullptr && options.stop->load()) {
      result.stop_reason = "interrupted";
      break;
    }
    if (sim->distance_travelled_m() >= options.max_distance_m) {
      result.stop_reason = "distance limit reached";
      break;
    }
    if (static_cast<int>(result.records.size()) >= options.max_decisions) {
      result.stop_reason = "decision limit reached";
      break;
    }
    DecisionRecord rec;
    rec.index = static_cast<int>(result.records.size());
    rec.decision = explorer->Decide();
    rec.time_s = sim->time_s();
    rec.distance_m = sim->distance_travelled_m();
    rec.estimated_pose = explorer->EstimatedPose();
    rec.true_pose = sim->true_pose();
    rec.map_entropy = explorer->rbpf().MapEntropy();
    rec.trajectory_entropy = explorer->rbpf().TrajectoryEntropy();
    if (explorer->rbpf().initialized()) {
      // About the best particle, the pose that is reported and scored:
      // E|x_i - x_best|^2 = var x + var y + |mean - x_best|^2.
      const rbpf::RbpfMapper& f = explorer->rbpf();
      Eigen::Matrix3d cov;
      const Pose2 mean = f.PoseMean(&cov);
      const Pose2& best = f.particles()[static_cast<size_t>(f.BestParticleIndex())].pose;
      rec.pose_stddev_m = std::sqrt(std::max(
          0.0, cov(0, 0) + cov(1, 1) + (mean.translation() - best.translation()).squaredNorm()));
    }
    const camnet::Uncertainty cam = explorer->ekf().CameraMapUncertainty();
    rec.camera_trace = cam.trace;
    rec.camera_entropy = cam.entropy_nats;
    rec.truth = scorer.Score(*explorer, sim->true_pose());
    result.records.push_back(rec);
    DecisionRecord& record = result.records.back();
    const Decision& d = record.decision;
    if (d.done) {
      if (options.on_decision) options.on_decision(record);
      result.finished = !d.stuck;
      result.stop_reason = d.reason;
      break;
    }
    const CandidateAction& a = *d.choice();
    // The plan's waypoints in the estimated map frame, and its final heading
    // (an exploration action faces its frontier) when it is driven whole.
    const std::vector<Pose2> plan =
        PathWaypoints(a.path.poses_map_robot, options.max_execution_m, options.waypoint_tolerance_m,
                      options.waypoint_spacing_m);
    const bool final_yaw = !plan.empty() && a.path.LengthM() <= options.max_execution_m;
    const double distance_before = sim->distance_travelled_m();
    const double yaw_before = sim->true_pose().yaw;
    bool failed = false, refused = false, moved = false;
    double backed = -1.0;  // metres the retreat drove (-1: none tried)
    try {
      try {
        FollowPlan(
            plan, final_yaw,
            [&] {
              Feed(sim->log(), &next, explorer);
              return explorer->EstimatedPose();
            },
            sim);
      } catch (const InputError& e) {
        failed = true;  // the segment was refused; what was driven stays
        record.execution_error = e.what();
        refused = record.execution_error.find("leaves free space") != std::string::npos;
      }
      Feed(sim->log(), &next, explorer);
      record.driven_m = sim->distance_travelled_m() - distance_before;
      // An action that moved the robot neither along nor around is not worth
      // choosing again (the goal is where the robot already is).
      moved = record.driven_m > 0.05 ||
              std::abs(NormalizeAngle(sim->true_pose().yaw - yaw_before)) > 0.05;
      if (!moved) {
        failed = true;
        if (record.execution_error.empty()) record.execution_error = "the robot did not move";
      }
      if (moved) retreat_cursor = std::numeric_limits<size_t>::max();
      if (refused && !moved && options.retreat_m > 0.0) {
        backed = Retreat(options.retreat_m, sim, &retreat_cursor);
        Feed(sim->log(), &next, explorer);
        char note[64];
        std::snprintf(note, sizeof(note), "; backed up %.2f m the way it came", backed);
        record.execution_error += note;
      }
    } catch (const std::exception& e) {
      // Anything else ends the loop; the decision is still reported.
      record.execution_error = e.what();
      if (options.on_decision) options.on_decision(record);
      throw;
    }
    if (options.on_decision) options.on_decision(record);
    if (failed) {
      // A plan made with less than the robot's radius may be refused where
      // the robot cannot pass; its goal may still be reachable. A goal the
      // robot did not move towards at all is remembered either way (it is
      // where the robot stands), and so is one whose plan was refused where
      // the retreat could not back up either: the next decision would make
      // the same plan from the same place (nearest-frontier seed 19 repeated
      // one 20 times and gave up with 96 % explored).
      const bool stuck = backed >= 0.0 && backed < 0.05;  // a retreat was tried and got nowhere
      if (!(d.below_robot_radius && refused) || stuck) explorer->ReportUnreachable(a.goal);
      if (++failures >= options.max_consecutive_failures) {
        result.stop_reason = "the robot could not follow " + std::to_string(failures) +
                             " plans in a row (estimate far from the truth)";
        break;
      }
    } else {
      failures = 0;
    }
  }
  result.final_score = scorer.Score(*explorer, sim->true_pose());
  result.distance_m = sim->distance_travelled_m();
  result.time_s = sim->time_s();
  return result;
}

}  // namespace sightline::exploration
