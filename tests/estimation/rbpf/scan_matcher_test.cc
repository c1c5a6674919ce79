#include "estimation/rbpf/scan_matcher.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "frontends/sim/simulator.h"
#include "frontends/sim/world_gen.h"
#include "tests/support/test_support.h"

namespace sightline::rbpf {
namespace {

// A map built from noise-free scans of the generated loop world at known
// poses, then a scan from a nearby pose matched from a perturbed start.
class ScanMatcherTest : public ::testing::Test {
 protected:
  void SetUp() override {
    sim::GeneratedWorldOptions o;
    o.kind = sim::GeneratedWorldOptions::Kind::kLoop;
    world_ = sim::GenerateWorld(o);
    // Walls of the generated world lie on cell boundaries; the 1 cm range
    // noise spreads end points over both sides, as real walls do anywhere.
    world_.laser.range_noise_stddev_m = 0.01;
  }
  LaserScan ScanAt(const Pose2& pose) {
    World w = world_;
    w.start_pose_map_robot = pose;
    sim::Simulator sim(w, {}, ++seed_);
    LaserScan s = sim.SimulateScan();
    // Put the scan in the map frame (odometry = truth here).
    s.pose_odom_robot = pose;
    s.pose_odom_laser = pose * w.laser.pose_robot_laser;
    return s;
  }
  // The map of three scans 0.3 m apart along the first corridor.
  grid::OccupancyGrid StartAreaMap() {
    grid::OccupancyGrid map{grid::GridOptions{}};
    for (double dx : {0.0, 0.3, 0.6}) {
      const Pose2 p = world_.start_pose_map_robot * Pose2(dx, 0.0, 0.0);
      const LaserScan s = ScanAt(p);
      map.IntegrateScan(s.ranges_m, s.angle_min_rad, s.angle_increment_rad, s.max_range_m,
                        p * s.pose_robot_laser());
    }
    return map;
  }
  World world_;
  uint64_t seed_ = 0;
};

TEST_F(ScanMatcherTest, RecoversThePoseFromAPerturbedStart) {
  const grid::OccupancyGrid map = StartAreaMap();
  const Pose2 p0 = world_.start_pose_map_robot;
  const ScanMatcher matcher{ScanMatcherOptions{}};
  const Pose2 truth = p0 * Pose2(0.45, 0.05, 0.03);
  const PreparedScan scan = matcher.Prepare(ScanAt(truth), map.resolution_m());
  ASSERT_GT(scan.size(), 100u);
  const Pose2 start = truth * Pose2(0.06, -0.04, 0.035);
  const MatchResult r = matcher.Optimize(map, scan, start);
  EXPECT_TRUE(r.success);
  // From 7 cm / 2 deg off to within 2 cm / 0.3 deg: the scan sees the loop's
  // corridor walls, which constrain the along-corridor direction only weakly.
  EXPECT_TRUE(testing::Pose2Near(truth, r.pose, 0.02, 0.005)) << r.evaluations << " evaluations";
  EXPECT_GT(r.evaluation.score, matcher.Evaluate(map, scan, start).score);
  EXPECT_GT(r.evaluation.log_likelihood, matcher.Evaluate(map, scan, start).log_likelihood);
}

TEST_F(ScanMatcherTest, WideSearchRecoversFromAnOdometryJump) {
  // 40 cm and 0.3 rad off, as after the MIT CSAIL log's odometry stalls: the
  // local search alone stays in a wrong basin, the triggered correlative
  // search finds the pose.
  const grid::OccupancyGrid map = StartAreaMap();
  const Pose2 p0 = world_.start_pose_map_robot;
  const Pose2 truth = p0 * Pose2(0.45, 0.05, 0.03);
  const Pose2 start = truth * Pose2(-0.3, 0.3, -0.3);
  ScanMatcherOptions local_only;
  local_only.wide_search_m = 0.0;
  const ScanMatcher local{local_only};
  const PreparedScan scan = local.Prepare(ScanAt(truth), map.resolution_m());
  const MatchResult stuck = local.Optimize(map, scan, start);
  EXPECT_FALSE(testing::Pose2Near(truth, stuck.pose, 0.05, 0.02));
  EXPECT_FALSE(stuck.relocalized);

  const ScanMatcher matcher{ScanMatcherOptions{}};
  const MatchResult r = matcher.Optimize(map, scan, start);
  EXPECT_TRUE(r.success);
  EXPECT_TRUE(r.relocalized);
  EXPECT_TRUE(testing::Pose2Near(truth, r.pose, 0.02, 0.005)) << r.pose;
  // A motion prior that is sure of the start keeps the local result.
  const Eigen::Matrix3d certain = Eigen::Vector3d(1e8, 1e8, 1e8).asDiagonal();
  EXPECT_FALSE(matcher.Optimize(map, scan, start, true, &certain).relocalized);
}

TEST_F(ScanMatcherTest, MapRefineConvergesAndReportsTheInformation) {
  const grid::OccupancyGrid map = StartAreaMap();
  const Pose2 p0 = world_.start_pose_map_robot;
  const ScanMatcher matcher{ScanMatcherOptions{}};
  const Pose2 truth = p0 * Pose2(0.45, 0.05, 0.03);
  const PreparedScan scan = matcher.Prepare(ScanAt(truth), map.resolution_m());
  const Pose2 start = truth * Pose2(0.03, -0.02, 0.01);
  const Eigen::Matrix3d weak = Eigen::Vector3d(1.0, 1.0, 1.0).asDiagonal();
  const MapEstimate e = matcher.MapRefine(map, scan, start, start, weak, 1.0);
  EXPECT_TRUE(testing::Pose2Near(truth, e.pose, 0.01, 0.003)) << e.pose;
  // The scan's information dominates the weak prior and is positive definite.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(e.information);
  EXPECT_GT(eig.eigenvalues().minCoeff(), 10.0);
}

TEST_F(ScanMatcherTest, FailsOnAnEmptyMap) {
  const grid::OccupancyGrid empty{grid::GridOptions{}};
  const ScanMatcher matcher{ScanMatcherOptions{}};
  const PreparedScan scan = matcher.Prepare(ScanAt(world_.start_pose_map_robot), 0.05);
  const MatchResult r = matcher.Optimize(empty, scan, world_.start_pose_map_robot);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.evaluation.matched, 0);
}

TEST(ScanMatcherOptions, Validation) {
  ScanMatcherOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why));
  o.beam_step = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("beam_step"), std::string::npos);
}

}  // namespace
}  // namespace sightline::rbpf
