// The Explorer decision API: bad input, unreachable goals, determinism.
#include "exploration/explorer/explorer.h"

#include <gtest/gtest.h>

#include <cmath>

#include "frontends/io/world_file.h"
#include "frontends/sim/simulator.h"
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

// An explorer that drove the first 6 m of the corridor.
void DriveStart(const TestSetup& s, Explorer* e) {
  sim::Simulator sim(s.world, {}, 3);
  sim.DrivePath({{{6.0, 1.0}, {}}});
  const RunLog& log = sim.log();
  for (const RunLog::MessageRef& r : log.order) {
    if (r.type == RunLog::MessageType::kOdometry) e->AddOdometry(log.odometry[r.index]);
    if (r.type == RunLog::MessageType::kLaser) e->AddScan(log.scans[r.index]);
    if (r.type == RunLog::MessageType::kDetection) e->AddDetection(log.detections[r.index]);
  }
}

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

}  // namespace
}  // namespace sightline::exploration
