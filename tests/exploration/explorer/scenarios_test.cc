// The papers' scenarios (issue #6, item 7) on the shipped worlds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "exploration/explorer/exploration_loop.h"
#include "exploration/explorer/explorer.h"
#include "exploration/planning/costmap.h"
#include "exploration/planning/frontiers.h"
#include "exploration/planning/grid_planner.h"
#include "frontends/io/world_file.h"
#include "frontends/sim/simulator.h"
#include "tests/support/test_support.h"

namespace sightline::exploration {
namespace {

ExplorerOptions Options(const World& world, const std::string& strategy, int particles) {
  ExplorerOptions o;
  o.strategy_name = strategy;
  o.rbpf.num_particles = particles;
  ConfigureForWorld(world, &o);
  return o;
}

void Feed(const RunLog& log, size_t from, Explorer* e) {
  for (size_t i = from; i < log.order.size(); ++i) {
    const RunLog::MessageRef& r = log.order[i];
    if (r.type == RunLog::MessageType::kOdometry) e->AddOdometry(log.odometry[r.index]);
    if (r.type == RunLog::MessageType::kLaser) e->AddScan(log.scans[r.index]);
    if (r.type == RunLog::MessageType::kDetection) e->AddDetection(log.detections[r.index]);
  }
}

// A polyline from 'from' through 'points' as a PlannedPath, poses every 0.25 m.
PlannedPath Polyline(const Pose2& from, const std::vector<Eigen::Vector2d>& points) {
  PlannedPath p;
  p.poses_map_robot.push_back(from);
  Eigen::Vector2d at = from.translation();
  for (const Eigen::Vector2d& q : points) {
    const Eigen::Vector2d d = q - at;
    const int n = std::max(1, static_cast<int>(std::ceil(d.norm() / 0.25)));
    const double yaw = std::atan2(d.y(), d.x());
    for (int k = 1; k <= n; ++k) {
      const Eigen::Vector2d x = at + d * (static_cast<double>(k) / n);
      p.poses_map_robot.emplace_back(x.x(), x.y(), yaw);
    }
    at = q;
  }
  return p;
}

CandidateAction Action(ActionKind kind, const std::string& label, const PlannedPath& path) {
  CandidateAction a;
  a.kind = kind;
  a.label = label;
  a.path = path;
  a.goal = path.poses_map_robot.back().translation();
  a.length_m = path.LengthM();
  a.cost = a.length_m;
  return a;
}

// Stachniss et al. 2005, Fig. 1 / 7: in the ring corridor of the loop world,
// the robot drove counter-clockwise along three sides with a short laser and
// noisy odometry; the west side, between it and the start, is unknown. Three
// actions: (1) the frontier just ahead (unknown terrain only), (2) back to the
// start the long way over mapped ground (loop closure only), (3) through the
// unknown west side to the start (loop closure and unknown terrain).
TEST(Scenarios, InfoGainClosesTheLoopThroughUnknownTerrain) {
  World world = io::ReadWorldFile(testing::DataPath("worlds/loop/world.yaml"));
  // The paper's setting: the grid mapper alone (no camera network, so the
  // EKF's share of E[I] is zero and the choice is the RBPF's).
  world.cameras.clear();
  world.laser.max_range_m = 4.0;
  for (double& a : world.odometry_noise.alphas) a *= 3.0;
  sim::Simulator sim(world, {}, 11);
  ExplorerOptions o = Options(world, "infogain", 20);
  o.rbpf.motion_alphas = {0.05, 0.01, 0.05, 0.01};
  // 0.25 nats per metre of cost: since predicted beams fade into unknown
  // space as real ones do (RbpfMapper::UnknownFreePathM), the gains here are
  // about half what they were, and at 0.5 no action is worth its cost.
  o.strategy.alpha = 0.25;
  Explorer explorer(o, world.target, NetworkCamerasOf(world), world.start_pose_map_robot, 11);
  sim.DrivePath({{{39.0, 1.0}, {}}, {{39.0, 13.0}, {}}, {{14.0, 13.0}, {}}});
  Feed(sim.log(), 0, &explorer);

  // Actions 1 and 2 come from the planner on the best particle's map, as the
  // explorer makes them: the cheapest frontier, and the start (reachable
  // only the long way round). Action 3 crosses the unknown west side, which
  // no planner on the map can do; it is drawn in the map frame: along the
  // top corridor where the map has it, then down the west side to the start.
  const Pose2 robot = explorer.EstimatedPose();
  const double uncertainty_before = explorer.rbpf().TrajectoryEntropy();
  const planning::CostMap costmap(explorer.BestMap(), o.costmap);
  const planning::CostField field(costmap, robot.translation());
  ExplorationState state;
  state.map = &explorer.BestMap();
  state.robot = robot;
  state.start = world.start_pose_map_robot;
  state.costmap = &costmap;
  state.field = &field;
  state.frontiers = planning::FindFrontiers(explorer.BestMap(), costmap, o.frontiers);
  CandidateOptions co;
  co.place_revisits = co.loop_closing = co.camera_revisits = false;
  const std::vector<CandidateAction> planned = GenerateCandidates(state, co, nullptr);
  const CandidateAction* frontier = nullptr;
  const CandidateAction* origin = nullptr;
  for (const CandidateAction& a : planned) {
    if (a.kind == ActionKind::kExploration && (frontier == nullptr || a.cost < frontier->cost)) {
      frontier = &a;
    }
    if (a.kind == ActionKind::kOrigin) origin = &a;
  }
  ASSERT_NE(frontier, nullptr);
  ASSERT_NE(origin, nullptr);
  ASSERT_GT(origin->length_m, 60.0) << "the start must be reachable only the long way round";
  CandidateAction gap = Action(ActionKind::kExploration, "loop closure and unknown terrain",
                               Polyline(robot, {{1.0, robot.y}, {1.0, 1.0}, {5.0, 1.0}}));
  // Priced like corridor driving on the map (the long way's cost per metre).
  gap.cost = gap.length_m * origin->cost / std::max(origin->length_m, 1e-9);
  std::vector<CandidateAction> actions{*frontier, *origin, gap};
  actions[0].label = "unknown terrain (nearest frontier)";
  actions[1].label = "loop closure over mapped ground (the start, the long way)";
  DecisionContext ctx;
  ctx.candidates = actions;
  ctx.beliefs = {&explorer.rbpf(), &explorer.ekf()};
  ctx.ekf = &explorer.ekf();
  ctx.rng = Rng(5);
  StrategyOptions so = o.strategy;
  so.gain_samples = 3;
  std::unique_ptr<Strategy> infogain = MakeStrategy("infogain", so);
  const Decision d = infogain->Decide(ctx);
  ASSERT_EQ(d.candidates.size(), 3u);
  for (const CandidateAction& a : d.candidates) {
    ASSERT_TRUE(a.gain.has_value());
    std::cout << a.label << ": E[I] " << a.gain->total_nats << " (rbpf "
              << a.gain->per_belief[0].gain_nats << ", ekf " << a.gain->per_belief[1].gain_nats
              << "), cost " << a.cost << ", utility " << a.utility << "\n";
  }
  std::cout << "trajectory entropy now " << uncertainty_before << "\n";
  for (const CandidateAction& a : actions) {
    std::unique_ptr<Belief> c = explorer.rbpf().Clone();
    Rng r(7);
    c->IntegratePredictedObservations(a.path, r);
    const auto* m = static_cast<const rbpf::RbpfMapper*>(c.get());
    std::cout << a.label << ": traj " << explorer.rbpf().TrajectoryEntropy() << " -> "
              << m->TrajectoryEntropy() << ", map " << explorer.rbpf().MapEntropy() << " -> "
              << m->MapEntropy() << " resamplings " << explorer.rbpf().num_resamplings() << " -> "
              << m->num_resamplings() << " unknown info " << m->PredictedUnknownInformation()
              << " rate " << m->LearnedInformationPerArea() << "\n";
  }
  EXPECT_EQ(d.chosen, 2) << d.reason;
  // The loop closure through unknown terrain promises more than the frontier
  // ahead even before costs, and the long way round promises the least.
  EXPECT_GT(d.candidates[2].gain->total_nats, d.candidates[0].gain->total_nats);

  DecisionContext ctx2;
  ctx2.candidates = actions;
  ctx2.beliefs = ctx.beliefs;
  const Decision nearest = MakeStrategy("nearest-frontier", so)->Decide(ctx2);
  EXPECT_EQ(nearest.chosen, 0);
}

}  // namespace
}  // namespace sightline::exploration

namespace sightline::exploration {
namespace {

// Stachniss et al. 2005, Sec. VI-D / Fig. 6: a corridor without loops and a
// very short laser range; the robot loses track of its pose, and infogain
// chooses at least once to go back towards the well-known start to
// relocalize. Nearest-frontier never does (it only ever drives to frontiers).
// Laser only, as in the paper: with the corridor's five cameras and the
// camera EKF's 0.3 m fix floor, the gains of cameras not yet mapped keep
// infogain exploring for all 25 decisions (with the former 5 cm floor it
// returned to a camera); without them it drives back to the start from 29 m.
TEST(Scenarios, InfoGainReturnsTowardsTheStartInALoopFreeCorridor) {
  World world = io::ReadWorldFile(testing::DataPath("worlds/corridor/world.yaml"));
  world.cameras.clear();
  world.laser.max_range_m = 3.0;
  for (double& a : world.odometry_noise.alphas) a *= 3.0;
  sim::Simulator sim(world, {}, 4);
  ExplorerOptions o = Options(world, "infogain", 15);
  o.rbpf.motion_alphas = {0.05, 0.01, 0.05, 0.01};
  o.strategy.alpha = 0.25;  // as in the loop scenario above
  Explorer explorer(o, world.target, NetworkCamerasOf(world), world.start_pose_map_robot, 4);
  LoopOptions lo;
  lo.max_decisions = 25;
  lo.max_distance_m = 120.0;
  const LoopResult r = RunExploration(world, &sim, &explorer, lo);
  int returns = 0;
  const Eigen::Vector2d start = world.start_pose_map_robot.translation();
  for (const DecisionRecord& rec : r.records) {
    const CandidateAction* a = rec.decision.choice();
    if (a == nullptr) continue;
    std::cout << rec.index << " at " << rec.estimated_pose.x << "," << rec.estimated_pose.y << ": "
              << ActionKindName(a->kind) << " " << a->label << " -> " << a->goal.x() << ","
              << a->goal.y() << " gain " << (a->gain ? a->gain->total_nats : 0.0) << " cost "
              << a->cost << "\n";
    // A trip back towards the start: not to a frontier, from at least 6 m
    // out, ending at least 3 m closer to the start.
    const bool relocalize = a->kind != ActionKind::kExploration;
    const double robot_from_start = (rec.estimated_pose.translation() - start).norm();
    if (relocalize && robot_from_start >= 6.0 &&
        (a->goal - start).norm() < robot_from_start - 3.0) {
      ++returns;
    }
  }
  EXPECT_GE(returns, 1) << r.stop_reason;
}

}  // namespace
}  // namespace sightline::exploration
