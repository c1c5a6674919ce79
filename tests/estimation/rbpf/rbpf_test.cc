#include "estimation/rbpf/rbpf.h"

#include <gtest/gtest.h>

#include "frontends/io/path_file.h"
#include "frontends/io/world_file.h"
#include "frontends/sim/simulator.h"
#include "frontends/sim/world_gen.h"
#include "tests/support/test_support.h"

namespace sightline::rbpf {
namespace {

// A simulated drive around the shipped loop world (data/worlds/loop) with
// the world's odometry noise; returns the run log.
RunLog LoopRun(uint64_t seed, double odometry_scale = 1.0) {
  World world = io::ReadWorldFile(testing::DataPath("worlds/loop/world.yaml"));
  for (double& a : world.odometry_noise.alphas) a *= odometry_scale;
  world.cameras.clear();
  sim::Simulator sim(world, {}, seed);
  sim.DrivePath(io::ReadPathFile(testing::DataPath("worlds/loop/demo_path.txt")));
  return sim.log();
}

// Final position error of a trajectory of poses against the truth.
double FinalError(const RunLog& log, const Pose2& estimate) {
  return (log.true_poses.back().pose_map_robot.translation() - estimate.translation()).norm();
}

RbpfOptions SmallFilter(int particles) {
  RbpfOptions o;
  o.num_particles = particles;
  o.threads = 1;
  return o;
}

TEST(RbpfMapper, CorrectsOdometryDriftOnTheLoop) {
  const RunLog log = LoopRun(3, 4.0);
  RbpfMapper mapper(SmallFilter(10), 1);
  for (const LaserScan& s : log.scans) mapper.AddScan(s);
  ASSERT_GT(mapper.num_updates(), 50);
  const Pose2 estimate = mapper.particles()[mapper.BestParticleIndex()].pose;
  const double odometry_error = FinalError(log, log.scans.back().pose_odom_robot);
  const double slam_error = FinalError(log, estimate);
  // Measured: odometry 3.97 m, RBPF 0.43 m (seed 3). The ring corridor's
  // straight walls leave the along-corridor direction weakly constrained.
  EXPECT_GT(odometry_error, 1.0) << "the test needs real drift";
  EXPECT_LT(slam_error, 0.15 * odometry_error);
}

TEST(RbpfMapper, SameResultForAnyThreadCount) {
  const RunLog log = LoopRun(5);
  RbpfOptions one = SmallFilter(8), two = SmallFilter(8);
  two.threads = 2;
  RbpfMapper a(one, 9), b(two, 9);
  for (size_t i = 0; i < 200 && i < log.scans.size(); ++i) {
    a.AddScan(log.scans[i]);
    b.AddScan(log.scans[i]);
  }
  ASSERT_EQ(a.num_updates(), b.num_updates());
  EXPECT_EQ(a.num_resamplings(), b.num_resamplings());
  for (size_t i = 0; i < a.particles().size(); ++i) {
    EXPECT_EQ(a.particles()[i].pose.x, b.particles()[i].pose.x);
    EXPECT_EQ(a.particles()[i].pose.y, b.particles()[i].pose.y);
    EXPECT_EQ(a.particles()[i].pose.yaw, b.particles()[i].pose.yaw);
    EXPECT_EQ(a.particles()[i].map.Information(), b.particles()[i].map.Information());
  }
}

TEST(RbpfMapper, MapEntropyFallsAsTheRoomIsScanned) {
  const RunLog log = LoopRun(7);
  RbpfMapper mapper(SmallFilter(5), 2);
  std::vector<double> entropy;
  for (size_t i = 0; i < 120 && i < log.scans.size(); ++i) {
    if (mapper.AddScan(log.scans[i]).updated) entropy.push_back(mapper.MapEntropy());
  }
  ASSERT_GT(entropy.size(), 10u);
  // Scanning known space lowers the entropy a little per update; the few
  // grazing beams that raise it a little never outweigh it for long.
  EXPECT_LT(entropy.back(), entropy.front() - 5.0);
  int rises = 0;
  for (size_t i = 1; i < entropy.size(); ++i) rises += entropy[i] > entropy[i - 1] + 1e-9;
  EXPECT_LT(rises, static_cast<int>(entropy.size()) / 4);
}

TEST(RbpfMapper, TrajectoryEntropyRisesWhenOnlyOdometryIsLeft) {
  // After a few real scans, the laser sees nothing (every beam at max
  // range): the matcher fails, particles follow the motion model and the
  // trajectory posterior spreads.
  const RunLog log = LoopRun(11);
  RbpfMapper mapper(SmallFilter(20), 4);
  size_t i = 0;
  for (; i < log.scans.size() && mapper.num_updates() < 5; ++i) mapper.AddScan(log.scans[i]);
  const double before = mapper.TrajectoryEntropy();
  std::vector<double> entropy{before};
  for (; i < log.scans.size() && mapper.num_updates() < 25; ++i) {
    LaserScan blind = log.scans[i];
    std::fill(blind.ranges_m.begin(), blind.ranges_m.end(), blind.max_range_m);
    if (mapper.AddScan(blind).updated) entropy.push_back(mapper.TrajectoryEntropy());
  }
  ASSERT_EQ(mapper.num_updates(), 25);
  EXPECT_GT(entropy.back(), before + 1.0);
  EXPECT_GT(entropy.back(), entropy[entropy.size() / 2]);
}

TEST(RbpfMapper, RejectsBadInput) {
  RbpfOptions bad;
  bad.num_particles = 0;
  EXPECT_TRUE(testing::ThrowsInputError([&] { RbpfMapper m(bad, 1); }, {"num_particles"}));
  RbpfMapper mapper(SmallFilter(2), 1);
  LaserScan scan;
  scan.ranges_m = {1.0, NAN};
  scan.max_range_m = 8.0;
  scan.angle_increment_rad = 0.01;
  EXPECT_TRUE(testing::ThrowsInputError([&] { mapper.AddScan(scan); }, {"not finite"}));
  scan.ranges_m = {1.0, 2.0};
  scan.pose_odom_robot.x = INFINITY;
  EXPECT_TRUE(testing::ThrowsInputError([&] { mapper.AddScan(scan); }, {"odometry"}));
  EXPECT_FALSE(mapper.initialized());
}

TEST(RbpfMapper, CloneEvolvesIndependentlyAndPredictedScansInformTheMap) {
  const RunLog log = LoopRun(13);
  RbpfMapper mapper(SmallFilter(6), 3);
  for (size_t i = 0; i < 60 && i < log.scans.size(); ++i) mapper.AddScan(log.scans[i]);
  const double entropy = mapper.Entropy();
  std::unique_ptr<Belief> clone = mapper.Clone();
  // Turn around on the spot: the predicted scans see known and new space.
  const Pose2 here = mapper.particles()[mapper.BestParticleIndex()].pose;
  PlannedPath path;
  for (int k = 0; k <= 12; ++k) path.poses_map_robot.push_back(here * Pose2(0, 0, k * M_PI / 12));
  Rng rng(1);
  clone->IntegratePredictedObservations(path, rng);
  EXPECT_EQ(mapper.Entropy(), entropy);  // the original is untouched
  EXPECT_LT(clone->Entropy(), entropy);
}

}  // namespace
}  // namespace sightline::rbpf
