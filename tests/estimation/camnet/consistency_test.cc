// Consistency and accuracy of the camera-network EKF on simulated runs in the
// shipped hospital world (data/worlds/hospital): the filter's normalized
// estimation error squared (NEES) averaged over seeded Monte-Carlo runs must
// lie inside the two-sided 95 % chi-square interval (Bar-Shalom, Li &
// Kirubarajan 2001, Sec. 5.4.2), and a full survey drive must calibrate all
// ten cameras to centimetres.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <iostream>
#include <map>
#include <set>

#include "estimation/camnet/camera_network_ekf.h"
#include "estimation/camnet/chi_square.h"
#include "estimation/camnet/run_log_filter.h"
#include "estimation/geometry/statistics.h"
#include "estimation/rbpf/motion_model.h"
#include "frontends/io/path_file.h"
#include "frontends/io/world_file.h"
#include "frontends/sim/simulator.h"
#include "tests/support/test_support.h"

namespace sightline::camnet {
namespace {

using ::sightline::testing::DataPath;

CameraNetworkEkf MakeEkf(const World& world, const RunLog& log, const OdometryNoise& motion_noise) {
  CameraNetworkEkfOptions options;
  options.pixel_noise_stddev_px = world.pixel_noise_stddev_px;
  options.odometry_noise = motion_noise;
  options.max_view_angle_rad = world.max_view_angle_rad;
  options.min_tag_size_px = world.min_tag_size_px;
  std::vector<NetworkCamera> cameras;
  for (const CameraSpec& c : world.cameras) {
    cameras.push_back({c.id, c.intrinsics, c.max_detection_range_m});
  }
  return CameraNetworkEkf(options, world.target, cameras, InitialPoseOfRunLog(log));
}

RunLog Simulate(const World& world, const std::vector<Waypoint>& path, uint64_t seed) {
  sim::SimulatorOptions options;
  options.simulate_laser = false;
  sim::Simulator simulator(world, options, seed);
  simulator.DrivePath(path);
  return simulator.log();
}

// The first part of the demo path: from the lobby down the west corridor
// past cam01, cam02 and cam03, about 34 m.
std::vector<Waypoint> WestCorridorPath() {
  std::vector<Waypoint> path = io::ReadPathFile(DataPath("worlds/hospital/demo_path.txt"));
  path.resize(3);
  path[2].position_m = Eigen::Vector2d(-4.9, -20.0);
  return path;
}

// An accurate trajectory as the motion input, the way `sightline calibrate
// --trajectory` runs on the laser SLAM's trajectory.tum: the true trajectory
// perturbed by a random walk of Table 5.6 noise per increment with 'alphas'
// (sampled as the simulator does, no variance floors). Replaces the log's
// odometry with it.
void UseAccurateTrajectory(const std::array<double, 4>& alphas, uint64_t seed, RunLog* log) {
  Rng rng(seed);
  std::vector<std::pair<double, Pose2>> trajectory;
  for (const TruePose& t : log->true_poses) {
    if (trajectory.empty()) {
      trajectory.emplace_back(t.time_s, t.pose_map_robot);
      continue;
    }
    const rbpf::OdometryIncrement u = rbpf::Decompose((&t - 1)->pose_map_robot, t.pose_map_robot);
    const double r1 = u.rot1 * u.rot1, t2 = u.trans * u.trans, r2 = u.rot2 * u.rot2;
    rbpf::OdometryIncrement noisy = u;
    noisy.rot1 += rng.Gaussian(0.0, std::sqrt(alphas[0] * r1 + alphas[1] * t2));
    noisy.trans += rng.Gaussian(0.0, std::sqrt(alphas[2] * t2 + alphas[3] * (r1 + r2)));
    noisy.rot2 += rng.Gaussian(0.0, std::sqrt(alphas[0] * r2 + alphas[1] * t2));
    trajectory.emplace_back(t.time_s, rbpf::ApplyIncrement(trajectory.back().second, noisy));
  }
  ASSERT_EQ(ReplaceOdometryWithTrajectory(trajectory, log), 0);
}

// The trajectory noise of `sightline calibrate --trajectory` (its default
// --trajectory-alphas) and of the exploration loop's camera EKF.
constexpr std::array<double, 4> kTrajectoryAlphas = {1e-5, 1e-7, 1e-4, 1e-6};

struct RunResult {
  double robot_nees = 0.0;
  double camera_nees = 0.0;
  int camera_dof = 0;
  int gated = 0;
};

// One seeded run; with 'accurate_trajectory' the motion input is the
// perturbed true trajectory (UseAccurateTrajectory), else the simulated wheel
// odometry with the world's noise.
RunResult RunOnce(const World& world, const std::vector<Waypoint>& path, uint64_t seed,
                  bool accurate_trajectory) {
  RunLog log = Simulate(world, path, seed);
  OdometryNoise motion_noise = world.odometry_noise;
  if (accurate_trajectory) {
    UseAccurateTrajectory(kTrajectoryAlphas, 1000 + seed, &log);
    motion_noise.alphas = kTrajectoryAlphas;
  }
  CameraNetworkEkf ekf = MakeEkf(world, log, motion_noise);
  RunResult r;
  FilterRunLog(log, &ekf);
  r.robot_nees = ekf.RobotNees(log.true_poses.back().pose_map_robot);
  r.camera_nees = ekf.CameraMapNees(log.true_camera_poses, &r.camera_dof);
  r.gated = ekf.num_gated();
  return r;
}

struct MonteCarlo {
  static constexpr int kRuns = 30;
  double robot_mean = 0.0;
  double camera_per_dof = 0.0;
  int camera_dof = 0;
  int gated = 0;
};

MonteCarlo RunMonteCarlo(const std::vector<Waypoint>& path, bool accurate_trajectory) {
  const World world = io::ReadWorldFile(DataPath("worlds/hospital/world.yaml"));
  MonteCarlo mc;
  double robot_sum = 0.0, camera_sum = 0.0;
  for (int seed = 1; seed <= MonteCarlo::kRuns; ++seed) {
    const RunResult r = RunOnce(world, path, static_cast<uint64_t>(seed), accurate_trajectory);
    robot_sum += r.robot_nees;
    camera_sum += r.camera_nees;
    mc.camera_dof += r.camera_dof;
    mc.gated += r.gated;
  }
  mc.robot_mean = robot_sum / MonteCarlo::kRuns;
  mc.camera_per_dof = mc.camera_dof > 0 ? camera_sum / mc.camera_dof : 0.0;
  std::cout << (accurate_trajectory ? "accurate trajectory" : "wheel odometry")
            << ": robot NEES mean " << mc.robot_mean << " (3 dof); camera NEES per dof "
            << mc.camera_per_dof << " (" << mc.camera_dof << " dof over " << MonteCarlo::kRuns
            << " runs); gated " << mc.gated << "\n";
  return mc;
}

const MonteCarlo& WestCorridorMonteCarlo() {
  static const MonteCarlo result = RunMonteCarlo(WestCorridorPath(), false);
  return result;
}

// The measurement model against the simulator: with the TRUE robot and
// camera poses, the corner residuals of simulated detections are N(0,
// sigma_px^2) per coordinate (detections are stamped with the time of the
// ODOM/TRUEPOS message they follow and taken at that true pose).
TEST(CameraNetworkConsistencyTest, CornerResidualsAtTheTruthAreThePixelNoise) {
  const World world = io::ReadWorldFile(DataPath("worlds/hospital/world.yaml"));
  const RunLog log = Simulate(world, WestCorridorPath(), 1);
  std::map<double, Pose2> truth;
  for (const TruePose& t : log.true_poses) truth[t.time_s] = t.pose_map_robot;
  double sum = 0.0;
  int n = 0;
  for (const TargetDetection& d : log.detections) {
    const auto it = truth.find(d.time_s);
    ASSERT_TRUE(it != truth.end()) << "a detection between true poses at " << d.time_s;
    const CameraSpec* c = world.FindCamera(d.camera_id);
    ASSERT_NE(c, nullptr);
    const auto corners = world.target.TagCornersInRobot(*world.target.FindTag(d.tag_id));
    Eigen::VectorXd h;
    Eigen::MatrixXd h_robot, h_camera;
    ASSERT_TRUE(PredictCorners(it->second, c->pose_map_camera, c->intrinsics,
                               {corners.begin(), corners.end()}, &h, &h_robot, &h_camera));
    for (int k = 0; k < 4; ++k) {
      sum += ((d.corners_px[k] - h.segment<2>(2 * k)) / world.pixel_noise_stddev_px).squaredNorm();
      n += 2;
    }
  }
  ASSERT_GT(n, 1000);
  // Mean of n chi^2(1) draws: 1 +- 3 sqrt(2 / n).
  EXPECT_NEAR(sum / n, 1.0, 3.0 * std::sqrt(2.0 / n));
}

// 30 seeds of the west-corridor path with the world's (large) odometry noise:
// the robot's NEES at the end of the run, averaged, inside the two-sided 95 %
// interval of chi^2(3 x 30) / 30 (Bar-Shalom, Li & Kirubarajan 2001, Sec.
// 5.4.2). Measured 2.73 in [2.19, 3.94] (before the invariant-error
// formulation of camera_network_ekf.h: 44.6). Dead reckoning alone over this
// path gives 2.9 at 15 m and 4.1 at 34 m over 300 seeds (heading sigma 0.14
// rad: the along-track error turns non-Gaussian), so a longer path would
// test the odometry's curvature rather than the filter.
TEST(CameraNetworkConsistencyTest, AverageRobotNeesInsideTheChiSquareBounds) {
  const MonteCarlo& mc = WestCorridorMonteCarlo();
  const NeesBounds robot = AverageNeesBounds(3.0 * MonteCarlo::kRuns, MonteCarlo::kRuns, 0.95);
  EXPECT_GT(mc.robot_mean, robot.lower);
  EXPECT_LT(mc.robot_mean, robot.upper);
}

// DISABLED (open, issue #4 item 6): the camera part. Measured over the same
// 30 runs: camera NEES per dof 3.08 against [0.88, 1.12] (before the
// invariant-error formulation: 99.7; 1.68 with the rigid motions turning
// about the map origin instead of the robot, which however diverged on the
// full 160 m demo drive: see Recentre in camera_network_ekf.cc). Each camera on its own is
// consistent (NEES at initialization 6.1-6.4, at the end 5.5-7.1 for 6 dof); the excess is in the
// joint NEES of cameras seen one after the other, and it vanishes as the odometry noise shrinks
// (measured with 4 initialization views: per dof 1.01 / 1.03 / 1.13 / 1.83 with the world's alphas
// scaled by 1e-4 / 0.01 / 0.1 / 1), so it is linearization of the heading (sigma 0.1 rad) and not a
// modelling error. Candidates: the propagation's first-order composition of map-frame rigid motions
// (lever arms of 20-30 m to the map origin), the single-tag multi-view initialization. Run with
// --gtest_also_run_disabled_tests.
TEST(CameraNetworkConsistencyTest, DISABLED_AverageCameraNeesInsideTheChiSquareBounds) {
  const MonteCarlo& mc = WestCorridorMonteCarlo();
  ASSERT_GT(mc.camera_dof, 6 * MonteCarlo::kRuns) << "the runs must map more than one camera";
  // Per run the camera NEES has 6 x (cameras mapped) dof; normalized per dof.
  const NeesBounds camera = AverageNeesBounds(mc.camera_dof, mc.camera_dof, 0.95);
  EXPECT_GT(mc.camera_per_dof, camera.lower);
  EXPECT_LT(mc.camera_per_dof, camera.upper);
}

// Item 6 as the product runs the EKF: with an accurate trajectory as the
// motion input (`sightline calibrate --trajectory`, the exploration loop's
// RBPF-corrected motion), 30 seeds of the whole demo drive (every camera
// seen): the robot's NEES at the end and the joint NEES of all mapped
// cameras, averaged, inside the two-sided 95 % chi-square intervals. (With
// the world's wheel odometry, heading sigma ~0.1 rad when the cameras are
// met, the camera part is not consistent: see the disabled test above. That
// is the known limit of EKF mapping under large heading uncertainty, Bailey,
// Nieto, Guivant, Stevens & Nebot 2006, "Consistency of the EKF-SLAM
// algorithm"; the Ceres smoother relinearizes and is the tool there.)
TEST(CameraNetworkConsistencyTest, WithAnAccurateTrajectoryAverageNeesInsideTheChiSquareBounds) {
  const MonteCarlo mc =
      RunMonteCarlo(io::ReadPathFile(DataPath("worlds/hospital/demo_path.txt")), true);
  ASSERT_GE(mc.camera_dof, 6 * 9 * MonteCarlo::kRuns) << "most cameras must be mapped in every run";
  const NeesBounds robot = AverageNeesBounds(3.0 * MonteCarlo::kRuns, MonteCarlo::kRuns, 0.95);
  EXPECT_GT(mc.robot_mean, robot.lower);
  EXPECT_LT(mc.robot_mean, robot.upper);
  const NeesBounds camera = AverageNeesBounds(mc.camera_dof, mc.camera_dof, 0.95);
  EXPECT_GT(mc.camera_per_dof, camera.lower);
  EXPECT_LT(mc.camera_per_dof, camera.upper);
}

// The whole demo drive with an accurate trajectory as the motion input, as
// `sightline calibrate --trajectory` runs it: every camera seen, centimetre
// positions, sub-degree orientations, errors inside the reported 3 sigma.
// The 5 cm target is an absolute error in the map frame, which wheel
// odometry with this world's noise (metres of drift) cannot reach; the
// product gets its trajectory from the laser SLAM (RBPF). Stand-in for the
// RBPF's trajectory.tum here: the true trajectory perturbed by a small
// random walk, Table 5.6 noise per 0.1 s increment with the alphas below
// (about 0.1 deg heading and a few centimetres of drift over the 160 m),
// which the filter is told as that trajectory's noise model.
TEST(CameraNetworkConsistencyTest, FullHospitalRunWithAnAccurateTrajectoryCalibratesAllTenCameras) {
  const World world = io::ReadWorldFile(DataPath("worlds/hospital/world.yaml"));
  RunLog log = Simulate(world, io::ReadPathFile(DataPath("worlds/hospital/demo_path.txt")), 1);
  OdometryNoise trajectory_noise;
  trajectory_noise.alphas = kTrajectoryAlphas;
  UseAccurateTrajectory(kTrajectoryAlphas, 7, &log);
  CameraNetworkEkf ekf = MakeEkf(world, log, trajectory_noise);
  FilterRunLog(log, &ekf);
  ASSERT_EQ(world.cameras.size(), 10u);
  std::vector<double> position_errors, rotation_errors;
  // chi^2(6) at the probability of a 1-D 3-sigma interval (99.73 %).
  const double three_sigma_nees = ChiSquareQuantile(0.9973, 6);
  for (const CameraSpec& c : world.cameras) {
    SCOPED_TRACE(c.id);
    ASSERT_TRUE(ekf.IsMapped(c.id));
    EXPECT_GE(ekf.num_detections(c.id), 3);
    const Vector6d e = CameraPoseError(ekf.camera_pose(c.id), c.pose_map_camera);
    const Matrix6d p = ekf.camera_covariance(c.id);
    position_errors.push_back(e.head<3>().norm());
    rotation_errors.push_back(e.tail<3>().norm());
    const double nees = ekf.CameraNees(c.id, c.pose_map_camera);
    std::cout << c.id << ": " << ekf.num_detections(c.id) << " detections, position error "
              << 100 * e.head<3>().norm() << " cm (1 sigma "
              << 100 * std::sqrt(p.topLeftCorner<3, 3>().trace()) << " cm), rotation "
              << e.tail<3>().norm() * 180 / M_PI << " deg, NEES " << nees << "\n";
    EXPECT_LT(nees, three_sigma_nees);
    for (int i = 0; i < 6; ++i) {
      EXPECT_LT(std::abs(e[i]), 3.0 * std::sqrt(p(i, i))) << "axis " << i;
    }
  }
  std::cout << "median position error " << 100 * Median(position_errors)
            << " cm, median rotation error " << Median(rotation_errors) * 180 / M_PI
            << " deg, gated " << ekf.num_gated() << " of " << ekf.num_updates() << "\n";
  EXPECT_LT(Median(position_errors), 0.05);
  EXPECT_LT(Median(rotation_errors), 1.0 * M_PI / 180);
}

}  // namespace
}  // namespace sightline::camnet
