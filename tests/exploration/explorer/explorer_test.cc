// The Explorer decision API: bad input, unreachable goals, determinism.
#include "exploration/explorer/explorer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "exploration/explorer/exploration_loop.h"
#include "frontends/io/world_file.h"
#include "frontends/sim/simulator.h"
#include "tests/exploration/planning/planning_fixtures.h"
#include "tests/support/test_support.h"

namespace sightline::exploration {
namespace {

struct TestSetup {
  World world = io::ReadWorldFile(testing::DataPath("worlds/corridor/world.yaml"));
  std::vector<camnet::NetworkCamera> cameras;
  ExplorerOptions options;
  TestSetup(const std::string& strategy, int threads) {
    for (const CameraSpec& c : world.cameras) cameras.push_back({c.id, c.intrinsics, 8.0});
    options.strategy_name = strategy;
    options.rbpf.num_particles = 8;
    options.rbpf.threads = 1;
    options.strategy.threads = threads;
    options.ekf.pixel_noise_stddev_px = world.pixel_noise_stddev_px;
    options.costmap.robot_radius_m = world.robot_radius_m + 0.05;
  }
};

// Drives the corridor from its start to x = 'to_x' (y = 1) and feeds the
// explorer everything sensed; returns the run log.
RunLog DriveCorridor(const TestSetup& s, double to_x, Explorer* e) {
  sim::Simulator sim(s.world, {}, 3);
  sim.DrivePath({{{to_x, 1.0}, {}}});
  const RunLog& log = sim.log();
  for (const RunLog::MessageRef& r : log.order) {
    if (r.type == RunLog::MessageType::kOdometry) e->AddOdometry(log.odometry[r.index]);
    if (r.type == RunLog::MessageType::kLaser) e->AddScan(log.scans[r.index]);
    if (r.type == RunLog::MessageType::kDetection) e->AddDetection(log.detections[r.index]);
  }
  return log;
}

// An explorer that drove the first 6 m of the corridor.
void DriveStart(const TestSetup& s, Explorer* e) { DriveCorridor(s, 6.0, e); }

TEST(Explorer, WithoutScansItIsDoneAndSaysWhy) {
  TestSetup s("infogain", 1);
  Explorer e(s.options, s.world.target, s.cameras, s.world.start_pose_map_robot, 1);
  const Decision d = e.Decide();
  EXPECT_TRUE(d.done);
  EXPECT_NE(d.reason.find("no laser scan"), std::string::npos);
  EXPECT_TRUE(testing::ThrowsInputError([&] { e.BestMap(); }, {"no scan"}));
}

TEST(Explorer, RejectsNonFiniteOdometryAndUnknownStrategies) {
  TestSetup s("infogain", 1);
  Explorer e(s.options, s.world.target, s.cameras, s.world.start_pose_map_robot, 1);
  OdometryReading o;
  o.pose_odom_robot.x = NAN;
  EXPECT_TRUE(testing::ThrowsInputError([&] { e.AddOdometry(o); }, {"non-finite"}));
  s.options.strategy_name = "wander";
  EXPECT_TRUE(testing::ThrowsInputError(
      [&] { Explorer bad(s.options, s.world.target, s.cameras, s.world.start_pose_map_robot, 1); },
      {"wander", "infogain"}));
}

TEST(Explorer, AnUnreachableGoalIsNotOfferedAgain) {
  TestSetup s("nearest-frontier", 1);
  Explorer e(s.options, s.world.target, s.cameras, s.world.start_pose_map_robot, 1);
  DriveStart(s, &e);
  const Decision first = e.Decide();
  ASSERT_FALSE(first.done) << first.reason;
  const Eigen::Vector2d goal = first.choice()->goal;
  e.ReportUnreachable(goal);
  const Decision second = e.Decide();
  for (const CandidateAction& a : second.candidates) {
    if (a.kind == ActionKind::kExploration) {
      EXPECT_GT((a.goal - goal).norm(), 0.9);
    }
  }
}

// A room seen through a door narrower than the planning margin: its
// frontier has no path with the margin, which is not remembered as
// unreachable (the map or the radius may change), and with a smaller radius
// it is offered.
TEST(GenerateCandidates, AFrontierWithoutAPathIsSkippedNotRemembered) {
  using planning::test::Box;
  using planning::test::Draw;
  // Two rooms, [0, 4] and [4.1, 8] x [0, 4], joined by a 0.5 m door at
  // y in [1.7, 2.2]; the east room is known up to x = 6, unknown beyond.
  OccupancyMap map = planning::test::Room(8.0, 4.0, {{4.0, 0.0, 4.1, 4.0}});
  Draw(&map, {4.0, 1.7, 4.1, 2.2}, 0);
  Draw(&map, {6.0, 0.05, 7.95, 3.95}, OccupancyMap::kUnknown);
  const grid::OccupancyGrid grid = planning::test::ToGrid(map);
  ExplorationState state;
  state.map = &grid;
  state.robot = Pose2(1.0, 2.0, 0.0);
  state.start = state.robot;
  CandidateOptions co;
  co.place_revisits = co.loop_closing = co.camera_revisits = co.origin = false;
  const auto plan = [&](double radius, planning::UnreachableGoals* unreachable) {
    planning::CostMapOptions o;
    o.robot_radius_m = radius;
    const planning::CostMap costmap(grid, o);
    const planning::CostField field(costmap, state.robot.translation());
    ExplorationState s = state;
    s.costmap = &costmap;
    s.field = &field;
    s.frontiers = planning::FindFrontiers(grid, costmap, {});
    EXPECT_FALSE(s.frontiers.empty());
    std::vector<CandidateAction> c = GenerateCandidates(s, co, unreachable);
    for (CandidateAction& a : c) a.path = {};  // the costmap is gone
    return std::make_pair(s.frontiers, c);
  };
  planning::UnreachableGoals unreachable(1.0);
  const auto [frontiers, wide] = plan(0.35, &unreachable);
  EXPECT_TRUE(wide.empty());
  for (const planning::FrontierCluster& f : frontiers) EXPECT_FALSE(unreachable.Contains(f.goal));
  const auto [unused, narrow] = plan(0.2, &unreachable);
  ASSERT_EQ(narrow.size(), 1u);
  EXPECT_EQ(narrow[0].kind, ActionKind::kExploration);
  EXPECT_GT(narrow[0].goal.x(), 4.1);
  EXPECT_GT(narrow[0].length_m, 3.0);
}

// With the RBPF fix (the default), the camera EKF's robot follows the RBPF's
// estimate and its covariance stays near the fix's floor; on wheel odometry
// alone it drifts away and its covariance keeps growing.
TEST(Explorer, TheCameraEkfFollowsTheRbpfPoseWithItsSpread) {
  TestSetup s("nearest-frontier", 1);
  s.options.ekf.odometry_noise = s.world.odometry_noise;
  ASSERT_EQ(s.options.ekf_motion, ExplorerOptions::EkfMotion::kRbpfFix);
  s.options.rbpf_fix_floor_m = 0.05;    // a tight floor, for a tight bound below
  s.options.camera_fixes_rbpf = false;  // the two EKFs would fix the RBPF differently
  Explorer fixed(s.options, s.world.target, s.cameras, s.world.start_pose_map_robot, 1);
  s.options.ekf_motion = ExplorerOptions::EkfMotion::kOdometry;
  Explorer odometry(s.options, s.world.target, s.cameras, s.world.start_pose_map_robot, 1);
  DriveStart(s, &fixed);
  DriveStart(s, &odometry);
  const Pose2 rbpf = fixed.EstimatedPose();
  const Pose2 ekf = fixed.ekf().pose_map_robot();
  EXPECT_LT((ekf.translation() - rbpf.translation()).norm(), 0.05);
  EXPECT_LT(std::abs(NormalizeAngle(ekf.yaw - rbpf.yaw)), 2.0 * M_PI / 180.0);
  const Eigen::Matrix3d p_fixed = fixed.ekf().robot_covariance();
  const Eigen::Matrix3d p_odometry = odometry.ekf().robot_covariance();
  // At most the floor (5 cm, 1 deg) plus one update's odometry noise.
  EXPECT_LT(std::sqrt(p_fixed(0, 0) + p_fixed(1, 1)), 0.08);
  EXPECT_GT(p_odometry.trace(), 5.0 * p_fixed.trace());
  // Both filters see the same run: the same RBPF.
  EXPECT_EQ(fixed.EstimatedPose().x, odometry.EstimatedPose().x);
}

TEST(Explorer, MappedCamerasFixTheRbpfWhereTheRobotTrulyIs) {
  // The first 14 m of the corridor pass its first cameras: once mapped, each
  // of their detections gives the robot pose it implies. Those poses must be
  // where the robot truly was, within their own covariance, and each must
  // reach the RBPF's next update.
  TestSetup s("nearest-frontier", 1);
  s.options.ekf.odometry_noise = s.world.odometry_noise;
  s.options.camera_fixes_rbpf = true;
  Explorer e(s.options, s.world.target, s.cameras, s.world.start_pose_map_robot, 1);
  const RunLog log = DriveCorridor(s, 14.0, &e);
  e.Decide();  // flushes the last detections
  const auto& fixes = e.camera_fixes();
  ASSERT_GE(fixes.size(), 5u);
  double nees = 0.0, worst_m = 0.0;
  int inside_99 = 0;
  for (const Explorer::CameraFix& f : fixes) {
    auto it = std::find_if(log.true_poses.begin(), log.true_poses.end(),
                           [&](const TruePose& p) { return p.time_s >= f.time_s - 1e-9; });
    ASSERT_NE(it, log.true_poses.end());
    const Pose2& truth = it->pose_map_robot;
    const Eigen::Vector3d err(f.z_map_robot.x - truth.x, f.z_map_robot.y - truth.y,
                              NormalizeAngle(f.z_map_robot.yaw - truth.yaw));
    const double d2 = err.dot(f.covariance.ldlt().solve(err));
    nees += d2;
    inside_99 += d2 < 11.34;  // chi^2(3) 99 %
    worst_m = std::max(worst_m, err.head<2>().norm());
  }
  nees /= static_cast<double>(fixes.size());
  // Measured: 187 fixes, 0.06 m / 0.03 m / 0.02-0.13 rad standard
  // deviations, errors 0.05-0.13 m (the camera's own estimate error, shared
  // by all its fixes), mean NEES 4.3 for 3 dof: 1.4x overconfident, which
  // the RBPF's 4x inflation covers; 98 % inside the 99 % ellipsoid.
  EXPECT_LT(nees, 2.0 * 3.0);
  EXPECT_GT(inside_99, 0.9 * static_cast<double>(fixes.size()));
  EXPECT_LT(worst_m, 0.2);
  EXPECT_EQ(e.rbpf().num_pose_fixes_used(), static_cast<int>(fixes.size()));
}

TEST(ReplayCameraEkf, ReproducesTheRunsEkfAndFollowsMovedFixes) {
  // The first 14 m of the corridor, past its first cameras.
  TestSetup s("nearest-frontier", 1);
  s.options.ekf.odometry_noise = s.world.odometry_noise;
  // A tight floor, so that the fixes, not the odometry, place the robot
  // within these 14 m (at the default 0.3 m the EKF follows a moved fix
  // only over tens of metres).
  s.options.rbpf_fix_floor_m = 0.05;
  Explorer e(s.options, s.world.target, s.cameras, s.world.start_pose_map_robot, 1);
  const RunLog log = DriveCorridor(s, 14.0, &e);
  e.Decide();  // flushes the last detections
  const std::vector<EkfPoseFix>& fixes = e.ekf_pose_fixes();
  // One per update, and one at the first scan that initialized the filter.
  ASSERT_EQ(static_cast<int>(fixes.size()), e.rbpf().num_updates() + 1);
  const std::vector<std::string> ids = e.ekf().MappedCameraIds();
  ASSERT_GE(ids.size(), 2u);
  const double inf = std::numeric_limits<double>::infinity();

  // With the run's own fixes: the run's EKF, camera for camera.
  const camnet::CameraNetworkEkf same = ReplayCameraEkf(
      s.options, s.world.target, s.cameras, s.world.start_pose_map_robot, log, fixes, inf);
  ASSERT_EQ(same.MappedCameraIds(), ids);
  for (const std::string& id : ids) {
    EXPECT_LT((same.camera_pose(id).translation() - e.ekf().camera_pose(id).translation()).norm(),
              1e-9)
        << id;
    EXPECT_EQ(same.num_detections(id), e.ekf().num_detections(id)) << id;
  }

  // Every fix 0.4 m across the corridor: the cameras mapped from them move
  // across with the robot (the start's prior holds the first metres back;
  // measured 0.28 and 0.41 m).
  std::vector<EkfPoseFix> moved = fixes;
  for (EkfPoseFix& f : moved) f.pose_map_robot.y += 0.4;
  const camnet::CameraNetworkEkf shifted = ReplayCameraEkf(
      s.options, s.world.target, s.cameras, s.world.start_pose_map_robot, log, moved, inf);
  ASSERT_EQ(shifted.MappedCameraIds(), ids);
  for (const std::string& id : ids) {
    const Eigen::Vector3d d =
        shifted.camera_pose(id).translation() - e.ekf().camera_pose(id).translation();
    EXPECT_GT(d.y(), 0.25) << id;
    EXPECT_LT(d.y(), 0.45) << id;
    EXPECT_LT(std::abs(d.x()), 0.1) << id;
  }

  // Up to 5 s: only what was detected by then.
  const camnet::CameraNetworkEkf early = ReplayCameraEkf(
      s.options, s.world.target, s.cameras, s.world.start_pose_map_robot, log, fixes, 5.0);
  EXPECT_LT(early.MappedCameraIds().size(), ids.size());

  // A fix stamped between scans, and a motion input that has no fixes.
  std::vector<EkfPoseFix> stray = fixes;
  stray[3].time_s += 0.01;
  EXPECT_TRUE(testing::ThrowsInputError(
      [&] {
        ReplayCameraEkf(s.options, s.world.target, s.cameras, s.world.start_pose_map_robot, log,
                        stray, inf);
      },
      {"matches no scan"}));
  ExplorerOptions odometry = s.options;
  odometry.ekf_motion = ExplorerOptions::EkfMotion::kOdometry;
  EXPECT_TRUE(testing::ThrowsInputError(
      [&] {
        ReplayCameraEkf(odometry, s.world.target, s.cameras, s.world.start_pose_map_robot, log,
                        fixes, inf);
      },
      {"kRbpfFix"}));
}

TEST(Explorer, InfoGainDecisionsAreTheSameForAnyThreadCount) {
  TestSetup one("infogain", 1), two("infogain", 2);
  Explorer a(one.options, one.world.target, one.cameras, one.world.start_pose_map_robot, 5);
  Explorer b(two.options, two.world.target, two.cameras, two.world.start_pose_map_robot, 5);
  DriveStart(one, &a);
  DriveStart(two, &b);
  const Decision da = a.Decide(), db = b.Decide();
  ASSERT_EQ(da.candidates.size(), db.candidates.size());
  ASSERT_GT(da.candidates.size(), 2u);
  EXPECT_EQ(da.chosen, db.chosen);
  for (size_t i = 0; i < da.candidates.size(); ++i) {
    ASSERT_TRUE(da.candidates[i].gain && db.candidates[i].gain);
    EXPECT_EQ(da.candidates[i].gain->total_nats, db.candidates[i].gain->total_nats);
    EXPECT_EQ(da.candidates[i].utility, db.candidates[i].utility);
  }
  // Candidates of every kind the corridor offers after 6 m: frontiers ahead,
  // the origin behind, a camera already mapped.
  int kinds[5] = {0, 0, 0, 0, 0};
  for (const CandidateAction& c : da.candidates) ++kinds[static_cast<int>(c.kind)];
  EXPECT_GE(kinds[static_cast<int>(ActionKind::kExploration)], 1);
  EXPECT_EQ(kinds[static_cast<int>(ActionKind::kOrigin)], 1);
}

// Distance from p to the polyline through 'line'.
double DistanceToPolyline(const Eigen::Vector2d& p, const std::vector<Eigen::Vector2d>& line) {
  double best = (p - line.front()).norm();
  for (size_t k = 1; k < line.size(); ++k) {
    const Eigen::Vector2d d = line[k] - line[k - 1];
    const double t = std::clamp((p - line[k - 1]).dot(d) / d.squaredNorm(), 0.0, 1.0);
    best = std::min(best, (p - line[k - 1] - t * d).norm());
  }
  return best;
}

TEST(PathWaypoints, FollowAnArcAndAStraightWithinTheTolerance) {
  // A quarter circle of radius 2 m (poses every ~0.1 m), then 5 m straight.
  std::vector<Pose2> path;
  for (int k = 0; k <= 31; ++k) {
    const double a = -M_PI / 2 + (M_PI / 2) * k / 31.0;
    path.push_back({2.0 * std::cos(a), 2.0 + 2.0 * std::sin(a), a + M_PI / 2});
  }
  for (int k = 1; k <= 20; ++k) path.push_back({2.0 - 0.25 * k, 2.0, M_PI});
  const double tol = 0.02;
  const std::vector<Pose2> w = PathWaypoints(path, 1e9, tol, 1e9);
  ASSERT_GE(w.size(), 2u);
  EXPECT_EQ(w.back().translation(), path.back().translation());
  std::vector<Eigen::Vector2d> line{path.front().translation()};
  for (const Pose2& p : w) line.push_back(p.translation());
  for (const Pose2& p : path) EXPECT_LE(DistanceToPolyline(p.translation(), line), tol + 1e-12);
  // The straight part is one chord; the arc needs several (a chord of a
  // 2 m arc deviating <= 2 cm spans <= 0.57 m, so >= 6 of them).
  EXPECT_GE(w.size(), 7u);
  EXPECT_LE(w.size(), 14u);
  // A plan cut after 1.5 m ends at the pose where 1.5 m is reached.
  const std::vector<Pose2> cut = PathWaypoints(path, 1.5, tol, 1e9);
  ASSERT_FALSE(cut.empty());
  double len = 0.0;
  size_t k = 1;
  for (; k < path.size() && len < 1.5; ++k) {
    len += (path[k].translation() - path[k - 1].translation()).norm();
  }
  EXPECT_EQ(cut.back().translation(), path[k - 1].translation());
  EXPECT_TRUE(PathWaypoints({path.front()}, 1e9, tol, 1e9).empty());
  // With chords of at most 1 m the 5 m straight takes 5.
  const std::vector<Pose2> spaced = PathWaypoints(path, 1e9, tol, 1.0);
  EXPECT_EQ(spaced.size(), w.size() + 4);
  Eigen::Vector2d at = path.front().translation();
  for (const Pose2& p : spaced) {
    EXPECT_LE((p.translation() - at).norm(), 1.0 + 1e-12);
    at = p.translation();
  }
}

// The estimated map's corridor is slanted by 5 cm per metre against the true
// one (drift mapped in), and the filter, localized on that map, reports the
// robot that much to the side of where it truly is. A plan along the
// estimated corridor's centre line, moved by the estimate error where the
// robot sets out for each waypoint, stays within a few centimetres of the
// true centre line; moved by the error at its start only, its far end runs
// 0.9 m sideways, into the wall.
TEST(FollowPlan, MovesEachWaypointByTheEstimateErrorWhenTheRobotSetsOutForIt) {
  const World world = io::ReadWorldFile(testing::DataPath("worlds/corridor/world.yaml"));
  const Eigen::Vector2d s = world.start_pose_map_robot.translation();
  const double slope = 0.05;
  const auto estimated = [&](const Pose2& truth) {
    return Pose2(truth.x, truth.y + slope * (truth.x - s.x()), truth.yaw);
  };
  std::vector<Pose2> plan;
  for (int k = 1; k <= 18; ++k) plan.push_back(estimated(Pose2(s.x() + k, s.y(), 0.0)));
  plan.back().yaw = M_PI / 2;

  sim::Simulator sim(world, {}, 5);
  int calls = 0;
  FollowPlan(
      plan, true,
      [&] {
        ++calls;
        return estimated(sim.true_pose());
      },
      &sim);
  EXPECT_EQ(calls, static_cast<int>(plan.size()));
  EXPECT_NEAR(sim.true_pose().x, s.x() + 18.0, 1e-6);
  EXPECT_NEAR(sim.true_pose().y, s.y() + slope, 1e-6);  // the last metre's slant only
  EXPECT_NEAR(sim.true_pose().yaw, M_PI / 2, 1e-6);
  double widest = 0.0;
  for (const TruePose& t : sim.log().true_poses) {
    widest = std::max(widest, std::abs(t.pose_map_robot.y - s.y()));
  }
  EXPECT_LE(widest, slope + 1e-6);

  // The error at the start for the whole plan (the estimate never updates).
  sim::Simulator fixed(world, {}, 5);
  const Pose2 at_start = estimated(fixed.true_pose());
  EXPECT_TRUE(testing::ThrowsInputError(
      [&] {
        FollowPlan(
            plan, true, [&] { return at_start; }, &fixed);
      },
      {"leaves free space"}));
  EXPECT_GT(fixed.true_pose().x, s.x() + 3.0);  // what was driven stays driven
}

TEST(TruthScorer, ScoresCameraPosesFromAnySourceByIdAgainstTheWorld) {
  const World world = io::ReadWorldFile(testing::DataPath("worlds/corridor/world.yaml"));
  ASSERT_GE(world.cameras.size(), 2u);
  const TruthScorer scorer(world);
  const CameraSpec& a = world.cameras[0];
  const CameraSpec& b = world.cameras[1];
  // a exact; b 0.1 m off and turned 0.02 rad about z; an id the world lacks.
  Pose3 b_off = b.pose_map_camera;
  b_off.translation() += Eigen::Vector3d(0.06, 0.08, 0.0);
  b_off.linear() = b_off.linear() * Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitZ()).matrix();
  GroundTruthScore s;
  scorer.ScoreCameraPoses({{a.id, a.pose_map_camera}, {b.id, b_off}, {"no such camera", b_off}},
                          &s);
  EXPECT_EQ(s.cameras_mapped, 2);
  EXPECT_NEAR(s.camera_median_error_m, 0.05, 1e-12);  // median of 0 and 0.1
  EXPECT_NEAR(s.camera_median_error_rad, 0.01, 1e-9);
}

}  // namespace
}  // namespace sightline::exploration
