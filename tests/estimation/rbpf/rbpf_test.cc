#include "estimation/rbpf/rbpf.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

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

// The true robot pose at (or just before) time t.
Pose2 TruthAt(const RunLog& log, double t) {
  auto it = std::upper_bound(log.true_poses.begin(), log.true_poses.end(), t,
                             [](double time, const TruePose& p) { return time < p.time_s; });
  if (it != log.true_poses.begin()) --it;
  return it->pose_map_robot;
}

RbpfOptions SmallFilter(int particles) {
  RbpfOptions o;
  o.num_particles = particles;
  o.threads = 1;
  return o;
}

TEST(RbpfMapper, CorrectsOdometryDriftOnTheLoop) {
  // Eight seeded drives around the ring with 4x the world's odometry noise:
  // the final position error of the best particle against that of the
  // odometry. One drive says little (a 10-particle filter may close the
  // loop on a wrong hypothesis), so the median ratio is what is checked.
  std::vector<double> ratios;
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    const RunLog log = LoopRun(seed, 4.0);
    RbpfMapper mapper(SmallFilter(10), 1);
    for (const LaserScan& s : log.scans) mapper.AddScan(s);
    ASSERT_GT(mapper.num_updates(), 50);
    const Pose2 estimate = mapper.particles()[mapper.BestParticleIndex()].pose;
    const double odometry_error = FinalError(log, log.scans.back().pose_odom_robot);
    ASSERT_GT(odometry_error, 1.0) << "the test needs real drift (seed " << seed << ")";
    ratios.push_back(FinalError(log, estimate) / odometry_error);
  }
  std::sort(ratios.begin(), ratios.end());
  const double median = 0.5 * (ratios[3] + ratios[4]);
  // Measured: odometry 4.0-15.6 m; median ratio 0.07 (worst 0.45) with the
  // loop's door recesses, 0.14 (worst 0.61) on the plain ring, whose
  // featureless sides leave the along-corridor position to the odometry.
  EXPECT_LT(median, 0.12);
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
  EXPECT_EQ(mapper.num_unmatched_updates(), 0);
  const double before = mapper.TrajectoryEntropy();
  std::vector<double> entropy{before};
  for (; i < log.scans.size() && mapper.num_updates() < 25; ++i) {
    LaserScan blind = log.scans[i];
    std::fill(blind.ranges_m.begin(), blind.ranges_m.end(), blind.max_range_m);
    if (mapper.AddScan(blind).updated) entropy.push_back(mapper.TrajectoryEntropy());
  }
  ASSERT_EQ(mapper.num_updates(), 25);
  // Every blind update fell back to the motion model, and is counted so.
  EXPECT_EQ(mapper.num_unmatched_updates(), 20);
  EXPECT_GT(entropy.back(), before + 1.0);
  EXPECT_GT(entropy.back(), entropy[entropy.size() / 2]);
}

// Predicted gain of a path against what driving it brought: the corridor
// world (side rooms behind 1 m doors, 8 m laser), 6 m driven, then a 24 m
// path down the corridor predicted on a clone and driven for real.
struct GainCheck {
  double predicted = 0.0, realized = 0.0, free_path_m = 0.0;
};
GainCheck PredictAndDrive(bool attenuate) {
  World world = io::ReadWorldFile(testing::DataPath("worlds/corridor/world.yaml"));
  world.cameras.clear();
  sim::Simulator sim(world, {}, 2);
  sim.DrivePath({{{7.0, 1.0}, {}}});
  RbpfOptions o = SmallFilter(10);
  o.attenuate_unknown_beams = attenuate;
  RbpfMapper mapper(o, 3);
  size_t fed = 0;
  for (; fed < sim.log().scans.size(); ++fed) mapper.AddScan(sim.log().scans[fed]);
  GainCheck g;
  g.free_path_m = mapper.UnknownFreePathM();
  const Pose2 from = mapper.particles()[mapper.BestParticleIndex()].pose;
  PlannedPath path;
  for (double d = 0.0; d <= 24.0; d += 0.25) path.poses_map_robot.push_back(from * Pose2(d, 0, 0));
  const double before = mapper.Entropy();
  std::unique_ptr<Belief> clone = mapper.Clone();
  Rng rng(4);
  clone->IntegratePredictedObservations(path, rng);
  g.predicted = before - clone->Entropy();
  sim.DrivePath({{{31.0, 1.0}, {}}});
  for (; fed < sim.log().scans.size(); ++fed) mapper.AddScan(sim.log().scans[fed]);
  g.realized = before - mapper.Entropy();
  return g;
}

TEST(RbpfMapper, PredictedBeamsFadeIntoUnknownSpaceAsRealBeamsDo) {
  const GainCheck fading = PredictAndDrive(true);
  const GainCheck full = PredictAndDrive(false);
  std::printf("free path %.2f m; predicted %.1f (without fading %.1f), realized %.1f nats\n",
              fading.free_path_m, fading.predicted, full.predicted, fading.realized);
  // Real beams into unknown space stop at the rooms' and the corridor's
  // walls: the learned mean depth is a few metres, well under the 8 m range.
  // Measured: 2.33 m.
  EXPECT_GT(fading.free_path_m, 1.0);
  EXPECT_LT(fading.free_path_m, 4.0);
  EXPECT_EQ(full.free_path_m, 0.0);
  // The option changes predictions only: both drives are the same.
  EXPECT_NEAR(fading.realized, full.realized, 1e-9);
  // Measured on this 24 m path: 10.5 nats predicted with fading, 24.2
  // without, 18.2 realized. Here fading under-predicts (the beams through
  // the doors see shallow rooms); in the hospital, where predicted gains
  // without it were 2x the realized ones and 3-5x on paths over 20 m, it
  // brought them to 1.1-1.4x (tools/bench/results/exploration.md). Checked:
  // it discounts the deep cells, it does not fall below half the truth, and
  // without it the prediction stays under twice the truth.
  EXPECT_LT(fading.predicted, 0.6 * full.predicted);
  EXPECT_GT(fading.predicted, fading.realized / 2.0);
  EXPECT_LT(full.predicted, 2.0 * full.realized);
}

TEST(RbpfMapper, TrajectoryEntropyDropsWhenTheLoopIsClosed) {
  // Down the first corridor of the loop world and back: the laser works
  // while the robot is within 10 m of the start corner, and is blinded (no
  // valid beam) beyond, where it drives 10 m on, turns around and comes
  // back. Blind, the particles follow the motion model and the trajectory
  // posterior spreads; back on mapped ground the real scans re-localize the
  // particles against the start area (its end wall fixes the position along
  // the corridor), the weights tell them apart and resampling keeps the
  // consistent ones: the trajectory entropy falls, as when a loop is closed
  // (Stachniss et al. 2005, Sec. IV and Fig. 2).
  World world = io::ReadWorldFile(testing::DataPath("worlds/loop/world.yaml"));
  world.cameras.clear();
  for (double& a : world.odometry_noise.alphas) a *= 0.3;
  sim::Simulator sim(world, {}, 21);
  sim.DrivePath({{{20.0, 1.0}, M_PI}, {{3.0, 1.0}, M_PI}});
  const RunLog& log = sim.log();
  RbpfOptions options = SmallFilter(30);
  RbpfMapper mapper(options, 5);
  double before_blind = NAN, blind_end = NAN, after_return = NAN;
  bool was_blind = false, returned = false;
  for (const LaserScan& real : log.scans) {
    const bool blind = TruthAt(log, real.time_s).x > 10.0;
    LaserScan scan = real;
    if (blind) std::fill(scan.ranges_m.begin(), scan.ranges_m.end(), 0.0);
    if (blind && !was_blind) before_blind = mapper.TrajectoryEntropy();
    if (was_blind && !blind) {
      blind_end = mapper.TrajectoryEntropy();
      returned = true;
    }
    was_blind = blind;
    mapper.AddScan(scan);
  }
  after_return = mapper.TrajectoryEntropy();
  ASSERT_TRUE(returned);
  EXPECT_GT(blind_end, before_blind + 1.0);
  EXPECT_LT(after_return, blind_end - 0.5);
  // Back at the start the position is right again. Measured: 0.04 m, dead
  // reckoning 1.04 m; on the plain ring (no door recesses) the matcher slid
  // along the featureless corridor and ended 1.4 m off (README.md, "Known
  // limitations").
  const double odometry_error = FinalError(log, log.scans.back().pose_odom_robot);
  EXPECT_GT(odometry_error, 0.5);
  EXPECT_LT(FinalError(log, mapper.particles()[mapper.BestParticleIndex()].pose),
            0.3 * odometry_error);
}

TEST(RbpfMapper, PoseFixesHoldTheTrajectoryWhereTheLaserCannot) {
  // Drives around the ring with 4x the world's odometry noise; one filter
  // gets, every 4 m, a fix of the true pose with 5 cm / 1 deg noise, as a
  // mapped camera would give. The fixes must lower the error along the whole
  // drive (the laser alone leaves the along-corridor drift to the odometry),
  // not only at the end; a fix is moved to the update by the odometry (it
  // was taken between two updates). They cannot undo what is already in a
  // particle's map: the scan matched against a drifted map pulls the other
  // way, and only the weights can prefer the particles whose maps agree.
  std::vector<double> ratios;
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    const RunLog log = LoopRun(seed, 4.0);
    // The Laplace proposal (exploration's): the sampled one's K poses within
    // +-2 cm cannot move a particle towards a fix.
    RbpfOptions o = SmallFilter(10);
    o.proposal = RbpfOptions::Proposal::kLaplace;
    RbpfMapper fixed(o, 1), laser(o, 1);
    Rng noise(seed + 100);
    const double sm = 0.05, sr = M_PI / 180.0;
    const Eigen::Matrix3d r = Eigen::Vector3d(sm * sm, sm * sm, sr * sr).asDiagonal();
    double sum_fixed = 0.0, sum_laser = 0.0, since_fix = 0.0;
    int updates = 0;
    Pose2 last_odometry = log.scans.front().pose_odom_robot;
    for (const LaserScan& s : log.scans) {
      since_fix += (s.pose_odom_robot.translation() - last_odometry.translation()).norm();
      last_odometry = s.pose_odom_robot;
      if (since_fix > 4.0 && fixed.initialized()) {
        const Pose2 truth = TruthAt(log, s.time_s);
        fixed.AddPoseFix(Pose2(truth.x + sm * noise.Gaussian(), truth.y + sm * noise.Gaussian(),
                               truth.yaw + sr * noise.Gaussian()),
                         r, s.pose_odom_robot);
        since_fix = 0.0;
      }
      const bool updated = fixed.AddScan(s).updated;
      laser.AddScan(s);
      if (!updated) continue;
      const Eigen::Vector2d truth = TruthAt(log, s.time_s).translation();
      sum_fixed += (fixed.particles()[fixed.BestParticleIndex()].pose.translation() - truth).norm();
      sum_laser += (laser.particles()[laser.BestParticleIndex()].pose.translation() - truth).norm();
      ++updates;
    }
    ASSERT_GT(updates, 100);
    EXPECT_GT(fixed.num_pose_fixes_used(), 20) << "seed " << seed;
    ratios.push_back(sum_fixed / sum_laser);
  }
  std::sort(ratios.begin(), ratios.end());
  // Measured: mean error 0.30-0.46 m with the fixes against 0.71-1.29 m
  // without (ratios 0.23-0.65).
  EXPECT_LT(0.5 * (ratios[1] + ratios[2]), 0.6);
  EXPECT_LT(ratios[3], 1.0);
}

TEST(RbpfMapper, FixesOfOneSourceCountOnceAndSourcesAddUp) {
  // After a few updates the laser goes blind (every beam at max range: the
  // scan says nothing), and before the next update come fixes 0.4 m to the
  // robot's left, 1 cm standard deviation each. Ten from one source must
  // pull the particles as far as one does; one from each of two sources
  // further (the product of Gaussians: twice the information).
  const RunLog log = LoopRun(3);
  const auto left_shift = [&](int sources, int per_source) {
    RbpfMapper mapper(SmallFilter(20), 7);
    size_t i = 0;
    for (; i < log.scans.size() && mapper.num_updates() < 3; ++i) mapper.AddScan(log.scans[i]);
    const Pose2 before = mapper.PoseMean(nullptr);
    const Pose2 fix = before * Pose2(0.0, 0.4, 0.0);
    for (int s = 0; s < sources; ++s) {
      for (int k = 0; k < per_source; ++k) {
        mapper.AddPoseFix(fix, 1e-4 * Eigen::Matrix3d::Identity(), mapper.last_update_odometry(),
                          "camera " + std::to_string(s));
      }
    }
    const int updates = mapper.num_updates();
    for (; i < log.scans.size() && mapper.num_updates() == updates; ++i) {
      LaserScan blind = log.scans[i];
      std::fill(blind.ranges_m.begin(), blind.ranges_m.end(), blind.max_range_m);
      mapper.AddScan(blind);
    }
    EXPECT_EQ(mapper.num_pose_fixes_used(), sources * per_source);
    return Between(before, mapper.PoseMean(nullptr)).y;
  };
  const double none = left_shift(0, 0), one = left_shift(1, 1), ten = left_shift(1, 10),
               two = left_shift(2, 1);
  // Measured: none -0.002, one and ten 0.137, two 0.204 m: with k the
  // fix's information over the motion model's, 0.4 k / (1 + k) = 0.137
  // gives k = 0.52, and two sources 0.4 * 2k / (1 + 2k) = 0.204.
  EXPECT_GT(one, none + 0.05);
  EXPECT_NEAR(ten, one, 0.1 * one);
  EXPECT_GT(two, one + 0.03);
  EXPECT_LT(two, 0.4);
}

TEST(RbpfMapper, RejectsBadPoseFixes) {
  RbpfMapper mapper(SmallFilter(2), 1);
  const Eigen::Matrix3d good = 0.01 * Eigen::Matrix3d::Identity();
  EXPECT_TRUE(testing::ThrowsInputError(
      [&] { mapper.AddPoseFix(Pose2(NAN, 0.0, 0.0), good, Pose2()); }, {"pose fix", "non-finite"}));
  Eigen::Matrix3d indefinite = good;
  indefinite(2, 2) = -1.0;
  EXPECT_TRUE(testing::ThrowsInputError([&] { mapper.AddPoseFix(Pose2(), indefinite, Pose2()); },
                                        {"pose fix", "positive definite"}));
  Eigen::Matrix3d asymmetric = good;
  asymmetric(0, 1) = 0.005;
  EXPECT_TRUE(testing::ThrowsInputError([&] { mapper.AddPoseFix(Pose2(), asymmetric, Pose2()); },
                                        {"pose fix", "symmetric"}));
  // Before the first scan a fix has nothing to fix: ignored.
  mapper.AddPoseFix(Pose2(), good, Pose2());
  EXPECT_EQ(mapper.num_pose_fixes_used(), 0);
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

// Stachniss et al. 2005, Sec. V: beams that reach unknown cells are valued by
// the learned information per unknown area; driving further into the
// unexplored ring promises more map information than a short step, in both
// prediction modes (the fast one and every predicted scan through AddScan).
TEST(RbpfMapper, PredictedScansIntoUnknownSpaceCountTheUnknownArea) {
  const RunLog log = LoopRun(13);
  RbpfMapper mapper(SmallFilter(6), 3);
  for (size_t i = 0; i < 60 && i < log.scans.size(); ++i) mapper.AddScan(log.scans[i]);
  EXPECT_GT(mapper.LearnedInformationPerArea(), 0.01);
  EXPECT_LT(mapper.LearnedInformationPerArea(), std::log(2.0));
  const Pose2 here = mapper.particles()[mapper.BestParticleIndex()].pose;
  // Ahead along the unexplored ring: 1 m vs 6 m.
  const auto straight = [&](double length_m) {
    PlannedPath p;
    for (int k = 0; k <= static_cast<int>(length_m / 0.25); ++k) {
      p.poses_map_robot.push_back(Pose2(here.x + 0.25 * k * std::cos(here.yaw),
                                        here.y + 0.25 * k * std::sin(here.yaw), here.yaw));
    }
    return p;
  };
  for (RbpfOptions::Prediction mode :
       {RbpfOptions::Prediction::kWeights, RbpfOptions::Prediction::kFullUpdate}) {
    RbpfOptions o = SmallFilter(6);
    o.prediction = mode;
    RbpfMapper m(o, 3);
    for (size_t i = 0; i < 60 && i < log.scans.size(); ++i) m.AddScan(log.scans[i]);
    std::unique_ptr<Belief> far = m.Clone(), near = m.Clone();
    Rng r1(2), r2(2);
    far->IntegratePredictedObservations(straight(6.0), r1);
    near->IntegratePredictedObservations(straight(1.0), r2);
    const auto* a = static_cast<const RbpfMapper*>(far.get());
    const auto* b = static_cast<const RbpfMapper*>(near.get());
    EXPECT_GT(b->PredictedUnknownInformation(), 0.0);
    EXPECT_GT(a->PredictedUnknownInformation(), 2.0 * b->PredictedUnknownInformation());
    EXPECT_LT(a->MapEntropy(), b->MapEntropy());
    EXPECT_LT(b->MapEntropy(), m.MapEntropy());
    EXPECT_EQ(m.PredictedUnknownInformation(), 0.0);
  }
}

TEST(UnobservedMemory, WeighsACellByItsMisses) {
  UnobservedMemory m;
  m.cell_m = 0.2;
  const Eigen::Vector2d a(-0.05, 3.1), same(-0.15, 3.15), other(0.05, 3.1), below(-0.05, -3.1);
  EXPECT_EQ(m.Key(a), m.Key(same));
  EXPECT_NE(m.Key(a), m.Key(other));  // x = -0.05 and 0.05 lie in different cells
  EXPECT_NE(m.Key(a), m.Key(below));  // negative y does not alias positive y
  EXPECT_EQ(m.Weight(a), 1.0);
  m.AddMiss(a);
  m.AddMiss(same);
  EXPECT_DOUBLE_EQ(m.Weight(a), 1.0 / 3.0);
  EXPECT_EQ(m.Weight(other), 1.0);
  EXPECT_EQ(m.Weight(below), 1.0);
}

// Real updates remember where predicted beams reached unknown space that the
// real scan left unknown; a clone shares the memory without changing it.
TEST(RbpfMapper, RealScansRememberUnknownSpaceTheyDidNotObserve) {
  const RunLog log = LoopRun(13);
  RbpfMapper mapper(SmallFilter(6), 3);
  for (size_t i = 0; i < 60 && i < log.scans.size(); ++i) mapper.AddScan(log.scans[i]);
  const UnobservedMemory& memory = mapper.unobserved_memory();
  ASSERT_FALSE(memory.misses.empty());
  int repeated = 0;
  for (const auto& [key, misses] : memory.misses) {
    EXPECT_GE(misses, 1);
    repeated += misses >= 2 ? 1 : 0;
  }
  EXPECT_GT(repeated, 0);  // the same unseen space, looked at from several poses
  std::unique_ptr<Belief> clone = mapper.Clone();
  const size_t before = memory.misses.size();
  PlannedPath turn;
  const Pose2 here = mapper.particles()[mapper.BestParticleIndex()].pose;
  for (int k = 0; k <= 12; ++k) turn.poses_map_robot.push_back(here * Pose2(0, 0, k * M_PI / 12));
  Rng rng(4);
  clone->IntegratePredictedObservations(turn, rng);
  EXPECT_EQ(mapper.unobserved_memory().misses.size(), before);
}

}  // namespace
}  // namespace sightline::rbpf
