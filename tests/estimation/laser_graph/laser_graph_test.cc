// The laser pose-graph back end (estimation/laser_graph): on simulated drives
// with a known trajectory, it keeps a right trajectory, pulls a slipped one
// back when the loop closes, and does not invent closures along a corridor.
#include "estimation/laser_graph/laser_graph.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "frontends/io/path_file.h"
#include "frontends/io/world_file.h"
#include "frontends/sim/simulator.h"
#include "tests/support/test_support.h"

namespace sightline::laser_graph {
namespace {

// The true pose at (or just before) time t.
Pose2 TruthAt(const RunLog& log, double t) {
  auto it = std::upper_bound(log.true_poses.begin(), log.true_poses.end(), t,
                             [](double time, const TruePose& p) { return time < p.time_s; });
  if (it != log.true_poses.begin()) --it;
  return it->pose_map_robot;
}

// Keyframes at the true poses, one per 0.5 m or 0.25 rad, as the RBPF
// updates.
std::vector<Keyframe> TrueKeyframes(const RunLog& log) {
  std::vector<Keyframe> kf;
  for (const LaserScan& s : log.scans) {
    const Pose2 p = TruthAt(log, s.time_s);
    if (!kf.empty()) {
      const Pose2 d = Between(kf.back().pose_map_robot, p);
      if (d.translation().norm() < 0.5 && std::abs(d.yaw) < 0.25) continue;
    }
    kf.push_back({s.time_s, p, &s});
  }
  return kf;
}

RunLog Drive(const std::string& world_name, const std::vector<Waypoint>& path) {
  World world = io::ReadWorldFile(testing::DataPath("worlds/" + world_name + "/world.yaml"));
  world.cameras.clear();
  sim::Simulator sim(world, {}, 3);
  sim.DrivePath(path);
  return sim.log();
}

// The hospital demo drive: from the lobby down the west corridor, round
// through the bottom hall and up the east corridor, back through the lobby.
RunLog HospitalDrive() {
  return Drive("hospital", io::ReadPathFile(testing::DataPath("worlds/hospital/demo_path.txt")));
}

// From keyframe 'from' on, the trajectory slips by 'slip' (applied in the
// map frame about keyframe 'from''s position): a filter's wrong match.
std::vector<Keyframe> Slipped(std::vector<Keyframe> kf, size_t from, const Pose2& slip) {
  const Pose2 pivot(kf[from].pose_map_robot.x, kf[from].pose_map_robot.y, 0.0);
  const Pose2 t = pivot * slip * pivot.Inverse();
  for (size_t k = from; k < kf.size(); ++k) kf[k].pose_map_robot = t * kf[k].pose_map_robot;
  return kf;
}

// The first keyframe halfway down the hospital's west corridor (y < -15),
// where the slip tests make the trajectory slip; 0 if there is none.
size_t WestCorridorKeyframe(const std::vector<Keyframe>& kf) {
  for (size_t k = 0; k < kf.size(); ++k) {
    const Pose2& p = kf[k].pose_map_robot;
    if (p.x < -3.0 && p.y < -15.0) return k;
  }
  return 0;
}

struct Errors {
  double max_m = 0.0, rms_m = 0.0;
};
Errors ErrorsAgainst(const std::vector<Keyframe>& truth, const std::vector<Pose2>& poses) {
  Errors e;
  double sum = 0.0;
  for (size_t k = 0; k < truth.size(); ++k) {
    const double d = (truth[k].pose_map_robot.translation() - poses[k].translation()).norm();
    e.max_m = std::max(e.max_m, d);
    sum += d * d;
  }
  e.rms_m = std::sqrt(sum / truth.size());
  return e;
}

std::vector<Pose2> PosesOf(const std::vector<Keyframe>& kf) {
  std::vector<Pose2> p;
  for (const Keyframe& k : kf) p.push_back(k.pose_map_robot);
  return p;
}

TEST(LaserGraph, TheTrueTrajectoryClosesItsLoopAndStaysPut) {
  const RunLog log = HospitalDrive();
  const std::vector<Keyframe> kf = TrueKeyframes(log);
  ASSERT_GT(kf.size(), 250u);
  const LaserGraphResult r = SmoothLaserGraph(kf, grid::GridOptions(), LaserGraphOptions());
  // The drive comes back through the lobby: loops are found there, all
  // consistent with the truth.
  EXPECT_GE(r.accepted, 2);
  EXPECT_EQ(r.rejected_inconsistent, 0);
  // Its steps agree with the simulated odometry within the motion model:
  // no slip.
  EXPECT_TRUE(r.slips.empty());
  for (const LoopClosure& c : r.closures) {
    EXPECT_LT(c.correction_m, 0.05) << c.from << " -> " << c.to;
  }
  const Errors e = ErrorsAgainst(kf, r.poses);
  // Every closure agrees with the trajectory (it is right), so each holds
  // its relative pose and the solution is the input, exactly.
  EXPECT_EQ(r.agreed, r.accepted);
  EXPECT_LT(e.max_m, 1e-6);
  // Searching only the nearest earlier visit per attempt (the default
  // searches three) makes fewer attempts, and is right again.
  ASSERT_EQ(LaserGraphOptions().max_visits_per_attempt, 3);
  LaserGraphOptions nearest;
  nearest.max_visits_per_attempt = 1;
  const LaserGraphResult v = SmoothLaserGraph(kf, grid::GridOptions(), nearest);
  EXPECT_LT(v.attempts, r.attempts);
  EXPECT_GE(v.accepted, 2);
  EXPECT_EQ(v.agreed, v.accepted);
  EXPECT_LT(ErrorsAgainst(kf, v.poses).max_m, 1e-6);
}

TEST(LaserGraph, PullsASlippedTrajectoryBackWhenTheLoopCloses) {
  const RunLog log = HospitalDrive();
  const std::vector<Keyframe> truth = TrueKeyframes(log);
  // Halfway down the west corridor (y = -15) the trajectory slips 0.3 m
  // back along it and turns 0.012 rad, as infogain seed 25's filter did:
  // by the time the drive is back in the lobby it is half a metre off, a
  // loop the filter could not close.
  const size_t from = WestCorridorKeyframe(truth);
  ASSERT_GT(from, 0u);
  const std::vector<Keyframe> slipped = Slipped(truth, from, Pose2(0.0, -0.3, 0.012));
  const Errors before = ErrorsAgainst(truth, PosesOf(slipped));
  ASSERT_GT(before.max_m, 0.5);
  // The slip is one 0.3 m step against the odometry's, which the slip test
  // undoes by itself (UndoesASlipAlongTheCorridorByTheOdometry below); it is
  // off here, so that the loop closures are what pulls the trajectory back.
  LaserGraphOptions closures;
  closures.slip_gate_chi2 = 0.0;
  const LaserGraphResult r = SmoothLaserGraph(slipped, grid::GridOptions(), closures);
  EXPECT_TRUE(r.slips.empty());
  // Closures between the lobby seen before the slip and after it are novel
  // (the slipped trajectory violates them); those among keyframes after the
  // slip agree with it.
  EXPECT_GE(r.accepted - r.agreed, 2);
  EXPECT_GE(r.agreed, 1);
  EXPECT_EQ(r.rejected_inconsistent, 0);
  // Only the lobby closes the loop, so the keyframes between the slip and
  // the lobby are pulled only part of the way: the slip included a 0.012
  // rad turn, which the walls of the corridor say cannot have happened
  // there, so the correction spreads along the loop. Measured: RMS error
  // 0.32 -> 0.26 m, largest 0.55 -> 0.51 m, last keyframe 0.003 m.
  const Errors after = ErrorsAgainst(truth, r.poses);
  // The agreed closures here (among keyframes after the slip) hold right
  // relative poses, so reconsidering them changes nothing (measured: the
  // same 4 of 6 agreed either way).
  LaserGraphOptions keep = closures;
  keep.reconsider_agreed = false;
  const LaserGraphResult kept = SmoothLaserGraph(slipped, grid::GridOptions(), keep);
  EXPECT_EQ(kept.agreed, r.agreed);
  EXPECT_NEAR(ErrorsAgainst(truth, kept.poses).rms_m, after.rms_m, 1e-3);
  // The novel closures support each other (they all see the one slip), so
  // none is refused as lone; demanding more support than there are novel
  // closures refuses them all, and the slipped input comes back unchanged.
  EXPECT_EQ(r.refused_unsupported, 0);
  LaserGraphOptions lone = closures;
  lone.min_novel_support = r.accepted - r.agreed;
  const LaserGraphResult refused = SmoothLaserGraph(slipped, grid::GridOptions(), lone);
  EXPECT_EQ(refused.refused_unsupported, r.accepted - r.agreed);
  EXPECT_EQ(refused.accepted, refused.agreed);
  EXPECT_LT(ErrorsAgainst(slipped, refused.poses).max_m, 1e-9);
  EXPECT_EQ(refused.attempts, refused.accepted + refused.rejected_inconsistent +
                                  refused.refused_score + refused.refused_ambiguous +
                                  refused.refused_reciprocal + refused.refused_unsupported);
  EXPECT_LT(after.max_m, 0.97 * before.max_m) << "before " << before.max_m;
  EXPECT_LT(after.rms_m, 0.9 * before.rms_m) << "before " << before.rms_m;
  // Where the loop closed (the last keyframes, past the lobby), the error is
  // the submap's own: centimetres.
  EXPECT_LT((truth.back().pose_map_robot.translation() - r.poses.back().translation()).norm(),
            0.08);
  // The map of the smoothed trajectory is closer to the map of the true
  // one: fewer cells occupied in one and free in the other.
  const grid::OccupancyGrid fixed = RenderMap(slipped, r.poses, grid::GridOptions());
  const grid::OccupancyGrid right = RenderMap(truth, PosesOf(truth), grid::GridOptions());
  const grid::OccupancyGrid broken = RenderMap(slipped, PosesOf(slipped), grid::GridOptions());
  auto disagreements = [&](const grid::OccupancyGrid& m) {
    CellIndex lo, hi;
    int bad = 0;
    if (!right.Bounds(&lo, &hi)) return -1;
    for (int y = lo.y; y <= hi.y; ++y)
      for (int x = lo.x; x <= hi.x; ++x) {
        const CellIndex c{x, y};
        bad += (right.IsOccupied(c) && m.IsFree(c)) || (right.IsFree(c) && m.IsOccupied(c));
      }
    return bad;
  };
  EXPECT_LT(disagreements(fixed), disagreements(broken));
}

TEST(LaserGraph, UndoesASlipAlongTheCorridorByTheOdometry) {
  // Halfway down the west corridor the filter's steps fall short of the
  // odometry's, as infogain seed 28's did (0.1-0.4 m where the wheels said
  // 0.5-0.6 m, six updates in a row, 1.9 m in all): here three steps each
  // 0.25 m short, back along the corridor, and everything after them
  // follows, 0.75 m off, a loop no closure within the search can bridge.
  const RunLog log = HospitalDrive();
  const std::vector<Keyframe> truth = TrueKeyframes(log);
  const size_t from = WestCorridorKeyframe(truth);
  ASSERT_GT(from, 0u);
  std::vector<Keyframe> slipped = truth;
  for (size_t k = from; k < from + 3; ++k) slipped = Slipped(slipped, k, Pose2(0.0, 0.25, 0.0));
  const Errors before = ErrorsAgainst(truth, PosesOf(slipped));
  ASSERT_GT(before.max_m, 0.7);
  const LaserGraphResult r = SmoothLaserGraph(slipped, grid::GridOptions(), LaserGraphOptions());
  // Exactly those three steps are slips (each is 5 standard deviations of
  // the model's translation noise), and with them replaced by the
  // odometry's the trajectory is the truth up to three odometry steps'
  // error. Measured: largest error 0.75 -> 0.03 m (RMS 0.02 m).
  EXPECT_EQ(r.slips, (std::vector<int>{static_cast<int>(from), static_cast<int>(from + 1),
                                       static_cast<int>(from + 2)}));
  EXPECT_EQ(r.slips_kept, 0);
  // Undone, the stretch after the slip lies on the lobby mapped before it:
  // fewer beams pass through the map's walls.
  EXPECT_LT(r.slip_through_wall_after, r.slip_through_wall_before);
  const Errors after = ErrorsAgainst(truth, r.poses);
  EXPECT_LT(after.max_m, 0.1) << "before " << before.max_m;
  // Without the slip test nothing bridges it: measured, 0.75 m off still
  // (RMS 0.68 m).
  LaserGraphOptions closures;
  closures.slip_gate_chi2 = 0.0;
  const LaserGraphResult c = SmoothLaserGraph(slipped, grid::GridOptions(), closures);
  EXPECT_TRUE(c.slips.empty());
  EXPECT_GT(ErrorsAgainst(truth, c.poses).max_m, 3.0 * after.max_m);
  // A step 0.1 m short (2 standard deviations) is left alone: the filter's
  // steps hold.
  std::vector<Keyframe> small = truth;
  small = Slipped(small, from, Pose2(0.0, 0.1, 0.0));
  const LaserGraphResult s = SmoothLaserGraph(small, grid::GridOptions(), LaserGraphOptions());
  EXPECT_TRUE(s.slips.empty());
}

TEST(LaserGraph, KeepsAStepThatClosedTheLoopOnTheOldMap) {
  // The other way a filter's step can leave its odometry: it had drifted
  // 0.3 m ahead down the west corridor (ten steps each 3 cm long, within
  // the motion model), then one update matched the mapped corridor and
  // pulled the particles back onto it, a loop the filter closed itself
  // (nearest-frontier seed 4 did this: 0.25 m short of the odometry, and
  // right). That step looks like a slip, but undoing it would put
  // everything after it 0.3 m off the map seen before; the map with it
  // undone has more beams through its walls, so it is kept.
  const RunLog log = HospitalDrive();
  const std::vector<Keyframe> truth = TrueKeyframes(log);
  const size_t from = WestCorridorKeyframe(truth);
  ASSERT_GT(from, 0u);
  std::vector<Keyframe> drifted = truth;
  for (size_t k = from; k < from + 10; ++k) drifted = Slipped(drifted, k, Pose2(0.0, -0.03, 0.0));
  drifted = Slipped(drifted, from + 10, Pose2(0.0, 0.3, 0.0));
  const LaserGraphResult r = SmoothLaserGraph(drifted, grid::GridOptions(), LaserGraphOptions());
  EXPECT_TRUE(r.slips.empty());
  EXPECT_EQ(r.slips_kept, 1);
  EXPECT_EQ(r.slip_through_wall_after, r.slip_through_wall_before);
  // After the pull the trajectory is the truth again.
  EXPECT_LT((truth.back().pose_map_robot.translation() - r.poses.back().translation()).norm(),
            0.05);
}

// The hospital demo drive with the world's camera network: a camera seen
// before a slip and again after it tells which side of the missed loop
// drifted, which the scan closures alone cannot (above: the correction
// spreads along the loop).
TEST(LaserGraph, CamerasTellTheDriftedSideOfAMissedLoop) {
  World world = io::ReadWorldFile(testing::DataPath("worlds/hospital/world.yaml"));
  sim::Simulator sim(world, {}, 3);
  sim.DrivePath(io::ReadPathFile(testing::DataPath("worlds/hospital/demo_path.txt")));
  const RunLog& log = sim.log();
  ASSERT_GT(log.detections.size(), 1000u);
  const std::vector<Keyframe> truth = TrueKeyframes(log);
  const size_t from = WestCorridorKeyframe(truth);
  ASSERT_GT(from, 0u);
  const Pose2 slip(0.0, -0.3, 0.012);
  const std::vector<Keyframe> slipped = Slipped(truth, from, slip);
  // The cameras where the slipped filter's EKF would have put them: a camera
  // first seen after the slip, slipped with the trajectory.
  const Pose2 pivot(truth[from].pose_map_robot.x, truth[from].pose_map_robot.y, 0.0);
  const Pose3 slipped_frame = Pose3FromPose2(pivot * slip * pivot.Inverse());
  std::vector<CameraStart> starts;
  for (const CameraSpec& c : world.cameras) {
    double first_seen = std::numeric_limits<double>::infinity();
    for (const TargetDetection& d : log.detections) {
      if (d.camera_id == c.id) first_seen = std::min(first_seen, d.time_s);
    }
    if (!std::isfinite(first_seen)) continue;
    const bool after = first_seen >= truth[from].time_s;
    starts.push_back(
        {c.id, c.intrinsics, after ? slipped_frame * c.pose_map_camera : c.pose_map_camera});
  }
  ASSERT_GE(starts.size(), 6u);
  // Stage 2's cameras: those starts, their frames at the stage-1 solution.
  int calls = 0;
  const CameraSource source = [&](const std::vector<Pose2>& solution) {
    ++calls;
    std::vector<Keyframe> at = slipped;
    for (size_t k = 0; k < at.size(); ++k) at[k].pose_map_robot = solution[k];
    return CameraConstraintsFromLog(log, at, world.target, starts, world.odometry_noise,
                                    world.pixel_noise_stddev_px, world.start_pose_map_robot,
                                    std::numeric_limits<double>::infinity());
  };
  const CameraConstraints frames = CameraConstraintsFromLog(
      log, slipped, world.target, starts, world.odometry_noise, world.pixel_noise_stddev_px,
      world.start_pose_map_robot, std::numeric_limits<double>::infinity());
  EXPECT_GT(frames.frames.size(), 500u);
  for (const CameraFrame& f : frames.frames) {
    ASSERT_GE(f.corners.size(), 4u);
    ASSERT_EQ(f.corners.size() % 4, 0u);
  }

  // As above, the slip test is off: the closures and the cameras are what
  // is tested here.
  LaserGraphOptions closures;
  closures.slip_gate_chi2 = 0.0;
  const LaserGraphResult alone = SmoothLaserGraph(slipped, grid::GridOptions(), closures);
  const LaserGraphResult with = SmoothLaserGraph(slipped, grid::GridOptions(), closures, source);
  EXPECT_EQ(calls, 1);
  ASSERT_GE(alone.accepted - alone.agreed, 2);  // the missed loop is found either way
  EXPECT_FALSE(alone.cameras_used);
  EXPECT_TRUE(with.cameras_used);
  const Errors before = ErrorsAgainst(truth, PosesOf(slipped));
  const Errors a = ErrorsAgainst(truth, alone.poses);
  const Errors w = ErrorsAgainst(truth, with.poses);
  // Measured: RMS 0.32 m slipped, 0.26 m with the closures alone, 0.15 m
  // with the cameras; largest 0.55, 0.51 and 0.25 m.
  EXPECT_LT(w.rms_m, 0.7 * a.rms_m) << "alone " << a.rms_m << ", before " << before.rms_m;
  EXPECT_LT(w.max_m, 0.7 * a.max_m) << "alone " << a.max_m;
  // The cameras come out where they are, the slipped ones pulled back.
  ASSERT_EQ(with.camera_poses.size(), starts.size());
  std::vector<double> errors;
  for (size_t c = 0; c < starts.size(); ++c) {
    for (const CameraSpec& spec : world.cameras) {
      if (spec.id == starts[c].id)
        errors.push_back(
            (with.camera_poses[c].translation() - spec.pose_map_camera.translation()).norm());
    }
  }
  std::sort(errors.begin(), errors.end());
  // Measured: 1.9-26 cm, median 7 cm; the slipped starts were up to half a
  // metre off.
  EXPECT_LT(errors[errors.size() / 2], 0.1);
  EXPECT_LT(errors.back(), 0.35);

  // Without a loop the filter missed the cameras stay out of the graph (the
  // source is not even asked): the right trajectory comes back exactly.
  calls = 0;
  const LaserGraphResult kept =
      SmoothLaserGraph(truth, grid::GridOptions(), LaserGraphOptions(), source);
  EXPECT_EQ(calls, 0);
  EXPECT_FALSE(kept.cameras_used);
  EXPECT_EQ(kept.agreed, kept.accepted);
  EXPECT_LT(ErrorsAgainst(truth, kept.poses).max_m, 1e-6);
}

TEST(LaserGraph, AFeaturelessCorridorGivesNoClosureAndNoHarm) {
  // The corridor world without loops, driven east and back: the way back
  // passes the same walls, but where they have no features a match fits
  // anywhere along them and must be refused, not believed.
  const RunLog log = Drive("corridor", {{{30.0, 1.0}, {}}, {{2.0, 1.0}, {}}});
  const std::vector<Keyframe> truth = TrueKeyframes(log);
  size_t turn = 0;
  for (size_t k = 0; k < truth.size(); ++k)
    if (truth[k].pose_map_robot.x > truth[turn].pose_map_robot.x) turn = k;
  const std::vector<Keyframe> slipped = Slipped(truth, turn + 2, Pose2(0.5, 0.0, 0.0));
  const LaserGraphResult r = SmoothLaserGraph(slipped, grid::GridOptions(), LaserGraphOptions());
  EXPECT_GT(r.attempts, 5);
  EXPECT_GT(r.refused_ambiguous, 5);
  EXPECT_EQ(r.accepted, 0);
  const Errors before = ErrorsAgainst(truth, PosesOf(slipped));
  const Errors after = ErrorsAgainst(truth, r.poses);
  EXPECT_LE(after.max_m, before.max_m + 0.05);
  EXPECT_LE(after.rms_m, before.rms_m + 0.02);
}

TEST(LaserGraph, BadInputIsAnInputErrorNamingTheKeyframe) {
  const RunLog log = Drive("loop", {{{6.0, 1.0}, {}}});
  std::vector<Keyframe> kf = TrueKeyframes(log);
  ASSERT_GE(kf.size(), 4u);
  std::vector<Keyframe> no_scan = kf;
  no_scan[2].scan = nullptr;
  EXPECT_TRUE(testing::ThrowsInputError(
      [&] { SmoothLaserGraph(no_scan, grid::GridOptions(), LaserGraphOptions()); },
      {"keyframe 2", "no scan"}));
  std::vector<Keyframe> nan = kf;
  nan[3].pose_map_robot.x = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(testing::ThrowsInputError(
      [&] { SmoothLaserGraph(nan, grid::GridOptions(), LaserGraphOptions()); },
      {"keyframe 3", "not finite"}));
  std::vector<Keyframe> order = kf;
  std::swap(order[1], order[2]);
  EXPECT_TRUE(testing::ThrowsInputError(
      [&] { SmoothLaserGraph(order, grid::GridOptions(), LaserGraphOptions()); },
      {"keyframe 2", "earlier"}));
  LaserGraphOptions bad;
  bad.near_best = 1.5;
  EXPECT_TRUE(testing::ThrowsInputError([&] { SmoothLaserGraph(kf, grid::GridOptions(), bad); },
                                        {"near_best"}));
  EXPECT_TRUE(testing::ThrowsInputError([&] { RenderMap(kf, {Pose2()}, grid::GridOptions()); },
                                        {"1 poses", "keyframes"}));
  // Too short for any loop: the input comes back unchanged.
  const LaserGraphResult r = SmoothLaserGraph(kf, grid::GridOptions(), LaserGraphOptions());
  EXPECT_EQ(r.attempts, 0);
  for (size_t k = 0; k < kf.size(); ++k)
    EXPECT_TRUE(testing::Pose2Near(kf[k].pose_map_robot, r.poses[k], 1e-12, 1e-12));
}

}  // namespace
}  // namespace sightline::laser_graph
