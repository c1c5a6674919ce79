#include "frontends/sim/simulator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <vector>

#include "frontends/io/path_file.h"
#include "frontends/io/world_file.h"
#include "frontends/sim/world_gen.h"
#include "tests/support/test_support.h"

namespace sightline::sim {
namespace {

using ::sightline::testing::DataPath;
using ::sightline::testing::Pose2Near;
using ::sightline::testing::ThrowsInputError;

// The generated corridor: free for x in [0, 40], y in [0, 2]; walls 0.2 m
// thick beyond; cameras cam01 (x 4, y 0, looking +x) ... cam05.
World Corridor() { return GenerateWorld({}); }

std::vector<Waypoint> Path(std::initializer_list<Eigen::Vector2d> points) {
  std::vector<Waypoint> out;
  for (const Eigen::Vector2d& p : points) out.push_back({p, std::nullopt});
  return out;
}

// Along the corridor and back, with a visit to the first side room.
std::vector<Waypoint> CorridorTour() {
  return Path({{5.0, 1.0}, {5.0, 3.7}, {5.0, 1.0}, {38.0, 1.0}, {2.0, 1.0}});
}

// --------------------------------------------------------------- determinism

TEST(SimulatorTest, SameSeedSameLogDifferentSeedDifferentNoise) {
  const World world = Corridor();
  auto run = [&](uint64_t seed) {
    Simulator sim(world, {}, seed);
    sim.DrivePath(Path({{12.0, 1.0}, {12.0, 1.0}}));
    return sim.log();
  };
  const RunLog a = run(7), b = run(7), c = run(8);
  ASSERT_EQ(a.odometry.size(), b.odometry.size());
  ASSERT_GT(a.scans.size(), 10u);
  ASSERT_GT(a.detections.size(), 10u);
  for (size_t i = 0; i < a.odometry.size(); ++i) {
    EXPECT_EQ(a.odometry[i].pose_odom_robot.vector(), b.odometry[i].pose_odom_robot.vector());
  }
  ASSERT_EQ(a.scans.size(), b.scans.size());
  for (size_t i = 0; i < a.scans.size(); ++i) EXPECT_EQ(a.scans[i].ranges_m, b.scans[i].ranges_m);
  ASSERT_EQ(a.detections.size(), b.detections.size());
  for (size_t i = 0; i < a.detections.size(); ++i) {
    EXPECT_EQ(a.detections[i].camera_id, b.detections[i].camera_id);
    for (int k = 0; k < 4; ++k) {
      EXPECT_EQ(a.detections[i].corners_px[k], b.detections[i].corners_px[k]);
    }
  }
  // The true trajectory does not depend on the seed; the noise does.
  ASSERT_EQ(a.true_poses.size(), c.true_poses.size());
  EXPECT_EQ(a.true_poses.back().pose_map_robot.vector(),
            c.true_poses.back().pose_map_robot.vector());
  EXPECT_NE(a.odometry.back().pose_odom_robot.vector(), c.odometry.back().pose_odom_robot.vector());
  EXPECT_NE(a.scans[3].ranges_m, c.scans[3].ranges_m);
}

// Each sensor draws from its own stream: switching one off leaves the others'
// noise unchanged.
TEST(SimulatorTest, SensorNoiseStreamsAreIndependent) {
  const World world = Corridor();
  auto run = [&](bool laser, bool cameras) {
    SimulatorOptions options;
    options.simulate_laser = laser;
    options.simulate_cameras = cameras;
    Simulator sim(world, options, 3);
    sim.DrivePath(Path({{14.0, 1.0}}));
    return sim.log();
  };
  const RunLog all = run(true, true), no_laser = run(false, true), no_cameras = run(true, false);
  EXPECT_TRUE(no_laser.scans.empty());
  EXPECT_TRUE(no_cameras.detections.empty());
  ASSERT_EQ(all.odometry.size(), no_laser.odometry.size());
  for (size_t i = 0; i < all.odometry.size(); ++i) {
    EXPECT_EQ(all.odometry[i].pose_odom_robot.vector(),
              no_laser.odometry[i].pose_odom_robot.vector());
    EXPECT_EQ(all.odometry[i].pose_odom_robot.vector(),
              no_cameras.odometry[i].pose_odom_robot.vector());
  }
  ASSERT_EQ(all.detections.size(), no_laser.detections.size());
  for (size_t i = 0; i < all.detections.size(); ++i) {
    EXPECT_EQ(all.detections[i].corners_px[2], no_laser.detections[i].corners_px[2]);
  }
  ASSERT_EQ(all.scans.size(), no_cameras.scans.size());
  for (size_t i = 0; i < all.scans.size(); ++i) {
    EXPECT_EQ(all.scans[i].ranges_m, no_cameras.scans[i].ranges_m);
  }
}

// ------------------------------------------------------------------- motion

TEST(SimulatorTest, KinematicsTimingAndMessageRates) {
  const World world = Corridor();
  SimulatorOptions options;
  options.start_time_s = 100.0;
  Simulator sim(world, options, 1);
  std::vector<Waypoint> path = Path({{6.0, 1.0}, {6.0, 1.5}});
  path.back().yaw_rad = M_PI;
  sim.DrivePath(path);
  const RunLog& log = sim.log();
  EXPECT_TRUE(Pose2Near(Pose2(6.0, 1.5, M_PI), sim.true_pose(), 1e-9, 1e-9));
  EXPECT_NEAR(sim.distance_travelled_m(), 5.5, 1e-9);
  // 5 m at 0.5 m/s (100 steps), a quarter turn at 1 rad/s (16 steps),
  // 0.5 m (10 steps), another quarter turn (16 steps), plus the start reading.
  ASSERT_EQ(log.odometry.size(), 1u + 100 + 16 + 10 + 16);
  ASSERT_EQ(log.true_poses.size(), log.odometry.size());
  for (size_t i = 0; i < log.odometry.size(); ++i) {
    EXPECT_NEAR(log.odometry[i].time_s, 100.0 + 0.1 * i, 1e-9);
    EXPECT_EQ(log.true_poses[i].time_s, log.odometry[i].time_s);
  }
  EXPECT_NEAR(sim.time_s(), 100.0 + 0.1 * 142, 1e-9);
  // Laser at 5 Hz, cameras at 10 Hz (every step), from the start.
  EXPECT_EQ(log.scans.size(), 142u / 2 + 1);
  EXPECT_NEAR(log.scans[1].time_s - log.scans[0].time_s, 0.2, 1e-9);
  // Messages are in time order; every step is ODOM then TRUEPOS.
  for (size_t i = 1; i < log.order.size(); ++i) {
    EXPECT_LE(log.MessageTime(log.order[i - 1]), log.MessageTime(log.order[i]) + 1e-12);
  }
  EXPECT_EQ(log.order[0].type, RunLog::MessageType::kOdometry);
  EXPECT_EQ(log.order[1].type, RunLog::MessageType::kTruePose);
  // The odometry frame starts at the true start pose.
  EXPECT_TRUE(Pose2Near(world.start_pose_map_robot, log.odometry[0].pose_odom_robot, 0, 0));
}

// Measured per control step against Probabilistic Robotics Table 5.6: for a
// straight step of length t (rot1 = rot2 = 0) the odometry increment is
// (t - e_trans) forward, t * e_rot1 sideways and -(e_rot1 + e_rot2) in yaw,
// with var(e_trans) = a3 t^2 and var(e_rot) = a2 t^2; for a turn in place by r
// (rot1 = 0, rot2 = r) it is e_trans forward with var a4 r^2 and r - e_rot2 in
// yaw with var a1 r^2. Distinct alphas make sure each sits in its place.
TEST(SimulatorTest, OdometryNoiseMatchesTheMotionModel) {
  World world = Corridor();
  world.odometry_noise.alphas = {0.2, 0.05, 0.1, 0.02};
  SimulatorOptions options;
  options.simulate_laser = false;
  options.simulate_cameras = false;
  Simulator sim(world, options, 11);
  std::vector<Waypoint> path;
  for (int lap = 0; lap < 3; ++lap) {
    path.push_back({{38.0, 1.0}, std::nullopt});
    path.push_back({{2.0, 1.0}, std::nullopt});
  }
  // Spin in place: each 120 deg turn is 20 full-rate steps and a short one.
  for (int i = 1; i <= 150; ++i) path.push_back({{2.0, 1.0}, i * 2.0 * M_PI / 3.0});
  sim.DrivePath(path);
  const RunLog& log = sim.log();

  const double t = 0.05;  // m per full-speed step
  const double r = 0.1;   // rad per full-rate turn step
  std::vector<double> fwd_err, rot1, yaw_err, spin_fwd, spin_yaw_err;
  for (size_t i = 1; i < log.odometry.size(); ++i) {
    const Pose2 truth =
        Between(log.true_poses[i - 1].pose_map_robot, log.true_poses[i].pose_map_robot);
    const Pose2 odo = Between(log.odometry[i - 1].pose_odom_robot, log.odometry[i].pose_odom_robot);
    if (std::abs(truth.x - t) < 1e-9 && std::abs(truth.yaw) < 1e-12) {
      fwd_err.push_back(odo.x - t);
      // atan(y/x) is rot1_hat, whatever the sign of trans_hat.
      rot1.push_back(std::atan(odo.y / odo.x));
      yaw_err.push_back(odo.yaw);
    } else if (std::abs(truth.x) < 1e-12 && std::abs(std::abs(truth.yaw) - r) < 1e-9) {
      spin_fwd.push_back(odo.x);
      spin_yaw_err.push_back(NormalizeAngle(odo.yaw - truth.yaw));
    }
  }
  ASSERT_GT(fwd_err.size(), 3000u);
  ASSERT_GT(spin_fwd.size(), 2500u);
  auto variance = [](const std::vector<double>& v) {
    double mean = 0.0, sq = 0.0;
    for (double x : v) mean += x;
    mean /= v.size();
    for (double x : v) sq += (x - mean) * (x - mean);
    return sq / (v.size() - 1);
  };
  auto mean = [](const std::vector<double>& v) {
    double m = 0.0;
    for (double x : v) m += x;
    return m / v.size();
  };
  const auto& a = world.odometry_noise.alphas;
  // Sample variances of N >= 2500 Gaussians are within 4 sqrt(2/N) < 12%.
  EXPECT_NEAR(variance(fwd_err) / (a[2] * t * t), 1.0, 0.12);
  EXPECT_NEAR(variance(rot1) / (a[1] * t * t), 1.0, 0.12);
  EXPECT_NEAR(variance(yaw_err) / (2.0 * a[1] * t * t), 1.0, 0.12);
  EXPECT_NEAR(variance(spin_fwd) / (a[3] * r * r), 1.0, 0.12);
  EXPECT_NEAR(variance(spin_yaw_err) / (a[0] * r * r), 1.0, 0.12);
  // Zero mean: within 4 standard errors.
  EXPECT_LT(std::abs(mean(fwd_err)), 4.0 * std::sqrt(a[2] * t * t / fwd_err.size()));
  EXPECT_LT(std::abs(mean(spin_yaw_err)), 4.0 * std::sqrt(a[0] * r * r / spin_yaw_err.size()));
}

TEST(SimulatorTest, ZeroNoiseOdometryIsTheTruth) {
  World world = Corridor();
  world.odometry_noise.alphas = {0, 0, 0, 0};
  SimulatorOptions options;
  options.simulate_laser = false;
  Simulator sim(world, options, 5);
  sim.DrivePath(CorridorTour());
  for (const TruePose& p : sim.log().true_poses) {
    ASSERT_TRUE(Pose2Near(p.pose_map_robot, p.pose_odom_robot, 1e-9, 1e-9));
  }
}

// -------------------------------------------------------------------- laser

// Beams that hit the side walls (y = 0 and y = 2) return the analytic
// distance; beams along the corridor return exactly max range.
TEST(SimulatorTest, LaserRangesMatchTheCorridorGeometry) {
  for (const double noise : {0.0, 0.01}) {
    SCOPED_TRACE(noise);
    World world = Corridor();
    world.laser.range_noise_stddev_m = noise;
    world.start_pose_map_robot = Pose2(20.0, 0.8, 0.0);
    Simulator sim(world, {}, 2);
    const LaserScan scan = sim.SimulateScan();
    ASSERT_EQ(scan.ranges_m.size(), 361u);
    EXPECT_NEAR(scan.angle_min_rad, -M_PI / 2, 1e-12);
    EXPECT_NEAR(scan.fov_rad(), M_PI, 1e-12);
    int compared = 0, max_range = 0;
    double sum_sq = 0.0;
    for (size_t i = 0; i < scan.ranges_m.size(); ++i) {
      const double a = scan.BeamAngle(i);
      const double s = std::sin(a);
      const double expected = std::abs(s) < 1e-12 ? 1e9 : (s > 0 ? 1.2 / s : 0.8 / -s);
      if (expected >= 8.0 + 0.05) {
        EXPECT_EQ(scan.ranges_m[i], 8.0) << "beam " << i;
        ++max_range;
        continue;
      }
      if (std::abs(expected - 8.0) < 0.05) continue;  // grazing the range limit
      // Doors (and the rooms behind them) break the wall; compare only where
      // the map has the wall cell the analytic ray enters.
      const Eigen::Vector2d hit =
          Eigen::Vector2d(20.0, 0.8) + (expected + 0.01) * Eigen::Vector2d(std::cos(a), s);
      if (world.map.ValueAt(hit) != 100) continue;
      const double error = scan.ranges_m[i] - expected;
      EXPECT_LE(std::abs(error), 5.0 * noise + 1e-9) << "beam " << i;
      EXPECT_LT(scan.ranges_m[i], 8.0);
      sum_sq += error * error;
      ++compared;
    }
    EXPECT_GT(compared, 250);
    EXPECT_GT(max_range, 5);
    if (noise > 0) {
      EXPECT_NEAR(std::sqrt(sum_sq / compared) / noise, 1.0, 0.2);
    }
    // Scan poses: the odometry pose at scan time and the mounting.
    EXPECT_TRUE(Pose2Near(sim.odometry_pose(), scan.pose_odom_robot, 0, 0));
    EXPECT_TRUE(Pose2Near(world.laser.pose_robot_laser, scan.pose_robot_laser(), 1e-12, 1e-12));
  }
}

// ------------------------------------------------------------------ cameras

// The corners of a tag as seen by a camera, computed here from scratch
// (pinhole + OpenCV radial-tangential distortion) from the true robot pose.
std::array<Eigen::Vector2d, 4> ExpectedCorners(const CameraSpec& camera, const TargetTag& tag,
                                               const Pose2& pose_map_robot) {
  const double h = 0.5 * tag.size_m;
  // AprilTag's object-point order (apriltag_pose.c).
  const Eigen::Vector3d corners_tag[4] = {{-h, h, 0}, {h, h, 0}, {h, -h, 0}, {-h, -h, 0}};
  Eigen::Matrix3d r_map_robot;
  r_map_robot << std::cos(pose_map_robot.yaw), -std::sin(pose_map_robot.yaw), 0,
      std::sin(pose_map_robot.yaw), std::cos(pose_map_robot.yaw), 0, 0, 0, 1;
  const Eigen::Vector3d t_map_robot(pose_map_robot.x, pose_map_robot.y, 0.0);
  const CameraIntrinsics& k = camera.intrinsics;
  std::array<Eigen::Vector2d, 4> out;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d p_robot =
        tag.pose_robot_tag.linear() * corners_tag[i] + tag.pose_robot_tag.translation();
    const Eigen::Vector3d p_map = r_map_robot * p_robot + t_map_robot;
    const Eigen::Vector3d p_cam = camera.pose_map_camera.linear().transpose() *
                                  (p_map - camera.pose_map_camera.translation());
    const double x = p_cam.x() / p_cam.z(), y = p_cam.y() / p_cam.z();
    const double r2 = x * x + y * y;
    const auto& d = k.distortion;  // k1 k2 p1 p2 k3
    const double radial = 1 + d[0] * r2 + d[1] * r2 * r2 + d[4] * r2 * r2 * r2;
    const double xd = x * radial + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x);
    const double yd = y * radial + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y;
    out[i] = Eigen::Vector2d(k.fx * xd + k.cx, k.fy * yd + k.cy);
  }
  return out;
}

TEST(SimulatorTest, DetectionCornersScatterAroundTheTrueProjection) {
  World world = Corridor();
  world.cameras[2].intrinsics.distortion = {-0.25, 0.08, 0.002, -0.001, -0.01};
  SimulatorOptions options;
  options.simulate_laser = false;
  Simulator sim(world, options, 9);
  sim.DrivePath(CorridorTour());
  const RunLog& log = sim.log();
  std::map<double, Pose2> truth;
  for (const TruePose& p : log.true_poses) truth[p.time_s] = p.pose_map_robot;

  const double sigma = world.pixel_noise_stddev_px;
  std::set<std::string> cameras;
  int beyond_4_sigma = 0, coordinates = 0;
  double sum_sq = 0.0, max_abs = 0.0;
  for (const TargetDetection& d : log.detections) {
    const CameraSpec* camera = world.FindCamera(d.camera_id);
    const TargetTag* tag = world.target.FindTag(d.tag_id);
    ASSERT_NE(camera, nullptr);
    ASSERT_NE(tag, nullptr);
    ASSERT_EQ(truth.count(d.time_s), 1u) << "detections happen at control steps";
    cameras.insert(d.camera_id);
    const auto expected = ExpectedCorners(*camera, *tag, truth[d.time_s]);
    for (int k = 0; k < 4; ++k) {
      for (int c = 0; c < 2; ++c) {
        const double e = d.corners_px[k][c] - expected[k][c];
        sum_sq += e * e;
        max_abs = std::max(max_abs, std::abs(e));
        beyond_4_sigma += std::abs(e) > 4.0 * sigma;
        ++coordinates;
      }
    }
  }
  EXPECT_EQ(cameras.size(), world.cameras.size());
  ASSERT_GT(coordinates, 8000);
  EXPECT_LE(beyond_4_sigma, coordinates / 1000) << "P(|N(0,1)| > 4) = 6e-5";
  EXPECT_LT(max_abs, 6.0 * sigma);
  EXPECT_NEAR(std::sqrt(sum_sq / coordinates) / sigma, 1.0, 0.05);
}

// Seen head-on, an upright tag's corners come in AprilTag's order:
// bottom-left, bottom-right, top-right, top-left (image y points down).
TEST(SimulatorTest, CornerOrderIsAprilTags) {
  World world = Corridor();
  // cam01 at (4, 0.05) looks +x; the robot faces it from 3.5 m ahead.
  world.start_pose_map_robot = Pose2(7.5, 1.0, M_PI);
  Simulator sim(world, {}, 1);
  std::array<Eigen::Vector2d, 4> c;
  ASSERT_TRUE(sim.VisibleCorners(world.cameras[0], world.target.tags[0], &c));
  EXPECT_LT(c[0].x(), c[1].x());
  EXPECT_GT(c[0].y(), c[3].y());
  EXPECT_GT(c[1].y(), c[2].y());
  EXPECT_LT(c[3].x(), c[2].x());
  // The back of the robot faces away: tag 2 is not visible, tags 1 and 3
  // (left, right) are seen edge-on, beyond the 75 deg limit.
  EXPECT_FALSE(sim.VisibleCorners(world.cameras[0], world.target.tags[2], &c));
  EXPECT_FALSE(sim.VisibleCorners(world.cameras[0], world.target.tags[1], &c));
}

TEST(SimulatorTest, OccludedCameraSeesNothing) {
  World world = Corridor();
  world.start_pose_map_robot = Pose2(7.5, 1.0, M_PI);
  const CameraSpec& cam01 = world.cameras[0];
  auto visible_tags = [&](const World& w) {
    Simulator sim(w, {}, 1);
    int n = 0;
    for (const TargetDetection& d : sim.SimulateDetections()) n += d.camera_id == cam01.id;
    return n;
  };
  ASSERT_GT(visible_tags(world), 0);
  // A wall across the corridor behind the robot changes nothing ...
  auto with_wall_at = [&](double x0) {
    World w = world;
    const GridGeometry& g = w.map.geometry();
    for (double x = x0; x < x0 + 0.2; x += 0.05) {
      for (double y = 0.0; y < 2.0; y += 0.05)
        w.map.set(g.WorldToCell({x + 0.025, y + 0.025}), 100);
    }
    return w;
  };
  EXPECT_EQ(visible_tags(with_wall_at(9.0)), visible_tags(world));
  // ... one between the camera and the robot hides it.
  const World occluded = with_wall_at(6.0);
  EXPECT_EQ(visible_tags(occluded), 0);
  Simulator sim(occluded, {}, 1);
  std::array<Eigen::Vector2d, 4> c;
  for (const TargetTag& tag : occluded.target.tags) {
    EXPECT_FALSE(sim.VisibleCorners(occluded.cameras[0], tag, &c));
  }
}

// With strong barrel distortion the polynomial folds points far outside the
// field of view back onto the image; they must not become detections.
TEST(SimulatorTest, TagsTooSmallInTheImageAreNotDetected) {
  // Drive away from the corridor's first camera: the tags shrink with distance.
  World world = Corridor();
  for (CameraSpec& c : world.cameras) c.max_detection_range_m = 100.0;
  world.pixel_noise_stddev_px = 0.0;
  auto run = [&](double min_tag_px) {
    World w = world;
    w.min_tag_size_px = min_tag_px;
    Simulator sim(w, {}, 3);
    sim.DrivePath(
        {{Eigen::Vector2d(world.start_pose_map_robot.x + 30.0, world.start_pose_map_robot.y),
          std::nullopt}});
    return sim.log().detections;
  };
  const auto all = run(0.0);
  const auto large = run(25.0);
  ASSERT_GT(all.size(), large.size());
  ASSERT_FALSE(large.empty());
  double smallest_all = 1e9;
  for (const TargetDetection& d : all) {
    for (int k = 0; k < 4; ++k)
      smallest_all = std::min(smallest_all, (d.corners_px[k] - d.corners_px[(k + 1) % 4]).norm());
  }
  EXPECT_LT(smallest_all, 25.0);
  for (const TargetDetection& d : large) {
    for (int k = 0; k < 4; ++k) {
      EXPECT_GE((d.corners_px[k] - d.corners_px[(k + 1) % 4]).norm(), 25.0);
    }
  }
}

TEST(SimulatorTest, DistortionFoldBackMakesNoFakeDetections) {
  World world = Corridor();
  world.cameras.clear();
  // The robot stands 4 m down the corridor from the camera, its back tag
  // facing it; the camera looks 61 deg to the left of it, where
  // r = tan(61 deg) = 1.8 is near the zero of r (1 - 0.3 r^2).
  world.start_pose_map_robot = Pose2(20.0, 1.0, 0.0);
  CameraSpec camera;
  camera.id = "fisheye";
  camera.intrinsics.width = 640;
  camera.intrinsics.height = 480;
  camera.intrinsics.fx = camera.intrinsics.fy = 800.0;
  camera.intrinsics.cx = 319.5;
  camera.intrinsics.cy = 239.5;
  camera.intrinsics.distortion = {-0.3, 0.0, 0.0, 0.0, 0.0};
  const Eigen::Vector3d position(16.0, 1.0, 0.6);
  const double off_axis = 61.0 * M_PI / 180.0;
  camera.pose_map_camera =
      LookAt(position, position + Eigen::Vector3d(std::cos(off_axis), std::sin(off_axis), 0.0));
  Simulator sim(world, {}, 1);
  const TargetTag& back = world.target.tags[2];  // faces the camera
  const auto naive = ExpectedCorners(camera, back, sim.true_pose());
  for (const Eigen::Vector2d& uv : naive) {
    ASSERT_TRUE(camera.intrinsics.InImage(uv)) << "the test needs a folded-back tag";
  }
  std::array<Eigen::Vector2d, 4> c;
  EXPECT_FALSE(sim.VisibleCorners(camera, back, &c));
  // The same camera sees the tag when it looks at it.
  camera.pose_map_camera = LookAt(position, {19.88, 1.0, 0.6});
  EXPECT_TRUE(sim.VisibleCorners(camera, back, &c));
}

// ------------------------------------------------------------ shipped paths

TEST(SimulatorTest, HospitalDemoPathIsSeenByTheCameraNetwork) {
  const World world = io::ReadWorldFile(DataPath("worlds/hospital/world.yaml"));
  SimulatorOptions options;
  options.simulate_laser = false;
  Simulator sim(world, options, 1);
  sim.DrivePath(io::ReadPathFile(DataPath("worlds/hospital/demo_path.txt")));
  std::set<std::string> seen;
  for (const TargetDetection& d : sim.log().detections) seen.insert(d.camera_id);
  EXPECT_GE(seen.size(), 8u);
  EXPECT_EQ(seen.size(), world.cameras.size()) << "the demo path passes every camera";
  EXPECT_GT(sim.distance_travelled_m(), 100.0);
}

TEST(SimulatorTest, EveryShippedDemoPathIsCollisionFree) {
  for (const char* name : {"corridor", "loop", "willow"}) {
    SCOPED_TRACE(name);
    const std::string dir = DataPath(std::string("worlds/") + name);
    const World world = io::ReadWorldFile(dir + "/world.yaml");
    SimulatorOptions options;
    options.simulate_laser = false;
    Simulator sim(world, options, 1);
    sim.DrivePath(io::ReadPathFile(dir + "/demo_path.txt"));
    std::set<std::string> seen;
    for (const TargetDetection& d : sim.log().detections) seen.insert(d.camera_id);
    EXPECT_EQ(seen.size(), world.cameras.size());
  }
}

// ------------------------------------------------------------- bad input

TEST(SimulatorTest, PathThroughAWallThrowsNamingTheWaypoint) {
  const World world = Corridor();
  Simulator sim(world, {}, 1);
  const std::vector<Waypoint> path = Path({{10.0, 1.0}, {12.0, 5.0}, {20.0, 1.0}});
  EXPECT_TRUE(ThrowsInputError([&] { sim.DrivePath(path); },
                               {"waypoint 2 of 3", "(12.00, 5.00)", "leaves free space"}));
  // The drive to the first waypoint stays in the log.
  EXPECT_TRUE(Pose2Near(Pose2(10.0, 1.0, 0.0), sim.true_pose(), 1e-9, 1e-9));
  EXPECT_GT(sim.log().odometry.size(), 180u);
  EXPECT_EQ(sim.log().true_poses.size(), sim.log().odometry.size());
  EXPECT_TRUE(
      Pose2Near(Pose2(10.0, 1.0, 0.0), sim.log().true_poses.back().pose_map_robot, 1e-9, 1e-9));
  // Grazing a wall counts too: the robot disc must stay in free space.
  Simulator grazing(world, {}, 1);
  EXPECT_TRUE(ThrowsInputError(
      [&] {
        grazing.DrivePath(Path({{10.0, 1.8}}));
      },
      {"waypoint 1 of 1", "occupied"}));
}

// One waypoint at a time (a driver correcting each by its estimate) logs the
// same drive as the whole path, and a refused one is named by its place in
// the driver's plan.
TEST(SimulatorTest, DrivingWaypointByWaypointIsDrivingThePath) {
  const World world = Corridor();
  const std::vector<Waypoint> path =
      Path({{6.0, 1.0}, {6.0, 1.2}, {12.0, 1.2}, {12.0, 1.2}, {14.0, 0.8}});
  Simulator whole(world, {}, 2), stepwise(world, {}, 2);
  whole.DrivePath(path);
  for (size_t i = 0; i < path.size(); ++i) stepwise.DriveToWaypoint(path[i], i, path.size());
  ASSERT_EQ(whole.log().odometry.size(), stepwise.log().odometry.size());
  ASSERT_EQ(whole.log().scans.size(), stepwise.log().scans.size());
  EXPECT_EQ(whole.log().scans.back().ranges_m, stepwise.log().scans.back().ranges_m);
  EXPECT_EQ(whole.true_pose().vector(), stepwise.true_pose().vector());
  EXPECT_EQ(whole.distance_travelled_m(), stepwise.distance_travelled_m());
  EXPECT_TRUE(ThrowsInputError(
      [&] {
        stepwise.DriveToWaypoint({{14.0, 5.0}, std::nullopt}, 6, 9);
      },
      {"waypoint 7 of 9", "(14.00, 5.00)", "leaves free space"}));
  EXPECT_EQ(whole.true_pose().vector(), stepwise.true_pose().vector());  // refused: not moved
}

TEST(SimulatorTest, RejectsUnusableWorldsAndOptions) {
  World world = Corridor();
  world.start_pose_map_robot = Pose2(-0.1, 1.0, 0.0);  // in the end wall
  EXPECT_TRUE(ThrowsInputError([&] { Simulator(world, {}, 1); }, {"start pose", "not free"}));
  world.start_pose_map_robot = Pose2(1.0, 0.1, 0.0);  // disc overlaps the wall
  EXPECT_TRUE(ThrowsInputError([&] { Simulator(world, {}, 1); }, {"start pose"}));
  SimulatorOptions options;
  options.dt_s = 0.0;
  std::string why;
  EXPECT_FALSE(options.IsValid(&why));
  EXPECT_TRUE(ThrowsInputError([&] { Simulator(Corridor(), options, 1); }, {"dt_s"}));
  EXPECT_TRUE(ThrowsInputError([&] { Simulator(World(), {}, 1); }, {"empty"}));
}

TEST(SimulatorTest, RunLogHeaderDeclaresTheTruth) {
  const World world = Corridor();
  Simulator sim(world, {}, 42);
  const RunLog& log = sim.log();
  ASSERT_EQ(log.cameras.size(), world.cameras.size());
  for (const CameraSpec& c : world.cameras) {
    const DeclaredCamera* d = log.FindCamera(c.id);
    ASSERT_NE(d, nullptr);
    EXPECT_EQ(d->width, c.intrinsics.width);
    ASSERT_TRUE(d->intrinsics.has_value());
    EXPECT_EQ(d->intrinsics->Params(), c.intrinsics.Params());
    ASSERT_EQ(log.true_camera_poses.count(c.id), 1u);
    EXPECT_TRUE(log.true_camera_poses.at(c.id).isApprox(c.pose_map_camera));
  }
  ASSERT_TRUE(log.target.has_value());
  EXPECT_EQ(log.target->tags.size(), world.target.tags.size());
  ASSERT_NE(log.FindParam("sim_seed"), nullptr);
  EXPECT_EQ(*log.FindParam("sim_seed"), "42");
  ASSERT_NE(log.FindParam("robot_front_laser_max"), nullptr);
  EXPECT_EQ(*log.FindParam("robot_front_laser_max"), "8");
  EXPECT_EQ(*log.FindParam("robot_front_laser_fov"), "180");
  EXPECT_EQ(*log.FindParam("sim_odometry_alpha3"), "0.03");
  EXPECT_NE(log.FindParam("sim_pixel_noise_px"), nullptr);
  // No PARAM value holds a blank (CARMEN splits lines on blanks).
  for (const auto& [name, value] : log.params) {
    EXPECT_EQ(value.find_first_of(" \t"), std::string::npos) << name;
  }
}

}  // namespace
}  // namespace sightline::sim
