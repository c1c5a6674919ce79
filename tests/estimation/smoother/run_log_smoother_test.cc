// The run-log smoother and the cross-check (run_log_smoother.h,
// crosscheck.h): the composed odometry covariance against Monte Carlo, the
// camera marginal against the PnP solver's Gauss-Newton covariance (the
// perturbation convention of corner_model.h), the comparisons on known
// numbers, and on the simulated hospital demo drive: smoother vs EKF camera
// errors, and a deliberately biased odometry flagged against an unbiased
// laser-like trajectory (with no flag on the unbiased run).
#include "estimation/smoother/run_log_smoother.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>

#include "estimation/camnet/camera_network_ekf.h"
#include "estimation/camnet/pose_solver.h"
#include "estimation/camnet/run_log_filter.h"
#include "estimation/rbpf/motion_model.h"
#include "estimation/smoother/crosscheck.h"
#include "frontends/io/path_file.h"
#include "frontends/io/world_file.h"
#include "frontends/sim/simulator.h"
#include "tests/support/test_support.h"

namespace sightline::smoother {
namespace {

using ::sightline::testing::DataPath;
using ::sightline::testing::Pose2Near;
using ::sightline::testing::ThrowsInputError;

// ------------------------------------------------ composed odometry noise

// Table 5.6 sampling of one increment, as the simulator draws it.
Pose2 SampleIncrement(const Pose2& pose, const Pose2& from, const Pose2& to,
                      const OdometryNoise& noise, Rng& rng) {
  const auto& a = noise.alphas;
  const rbpf::OdometryIncrement u = rbpf::Decompose(from, to);
  const double r1 = u.rot1 * u.rot1, t2 = u.trans * u.trans, r2 = u.rot2 * u.rot2;
  rbpf::OdometryIncrement noisy = u;
  noisy.rot1 += rng.Gaussian(0.0, std::sqrt(a[0] * r1 + a[1] * t2));
  noisy.trans += rng.Gaussian(0.0, std::sqrt(a[2] * t2 + a[3] * (r1 + r2)));
  noisy.rot2 += rng.Gaussian(0.0, std::sqrt(a[0] * r2 + a[1] * t2));
  return rbpf::ApplyIncrement(pose, noisy);
}

TEST(ComposeOdometry, MatchesTheMonteCarloCovarianceOfTheG2oError) {
  // A curve of 25 increments of 5 cm turning 0.05 rad each, then a turn in
  // place, far from the origin and at an odd heading.
  std::vector<Pose2> poses{Pose2(3.0, -2.0, 2.5)};
  for (int k = 0; k < 25; ++k) poses.push_back(poses.back() * Pose2(0.05, 0.0, 0.05));
  for (int k = 0; k < 5; ++k) poses.push_back(poses.back() * Pose2(0.0, 0.0, 0.1));
  OdometryNoise noise;
  noise.alphas = {0.01, 0.002, 0.01, 0.002};
  const RelativeMotion m = ComposeOdometry(poses, 0, poses.size() - 1, noise, 0.0);
  EXPECT_TRUE(Pose2Near(Between(poses.front(), poses.back()), m.measurement, 1e-12, 1e-12));

  Rng rng(3);
  const int samples = 20000;
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (int s = 0; s < samples; ++s) {
    Pose2 x = poses.front();
    for (size_t k = 0; k + 1 < poses.size(); ++k) {
      x = SampleIncrement(x, poses[k], poses[k + 1], noise, rng);
    }
    // The g2o error of the factor: Z^-1 (a^-1 b) with a exact.
    const Eigen::Vector3d e = G2oError2(poses.front(), x, m.measurement);
    sum += e * e.transpose();
  }
  const Eigen::Matrix3d sampled = sum / samples;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const double scale = std::sqrt(m.covariance(i, i) * m.covariance(j, j));
      EXPECT_NEAR(sampled(i, j), m.covariance(i, j), 0.05 * scale) << i << "," << j;
    }
  }
  // No motion: only the floor.
  const RelativeMotion still = ComposeOdometry({Pose2(), Pose2()}, 0, 1, noise, 1e-12);
  EXPECT_LT(still.covariance.norm(), 1e-11);
}

// ------------------------------------- the camera marginal's convention

// A camera seeing two tags of a target on a robot held at a known pose: the
// smoother's marginal, converted to the right perturbation, is the PnP
// solver's Gauss-Newton covariance sigma^2 (J^T J)^-1 over the same corners
// (camnet/pose_solver.h, in the same convention).
TEST(RunLogSmoother, CameraMarginalIsThePnpCovarianceInTheEkfsConvention) {
  const World world = io::ReadWorldFile(DataPath("worlds/hospital/world.yaml"));
  const CameraSpec& cam = world.cameras.front();
  // The robot 3 m in front of the camera, turned so two faces show.
  const Eigen::Vector3d ahead = cam.pose_map_camera * Eigen::Vector3d(0.0, 0.0, 3.0);
  const Pose2 robot(ahead.x(), ahead.y(), 0.7);
  std::vector<Eigen::Vector3d> points_robot;
  std::vector<Eigen::Vector2d> pixels;
  PoseGraphSmoother graph;
  graph.AddPose2(0, robot);
  graph.SetConstant(0);
  graph.AddPose3(1, cam.pose_map_camera);
  graph.AddPose3(2, Pose3::Identity());
  graph.SetConstant(2);
  for (const TargetTag& tag : world.target.tags) {
    for (const Eigen::Vector3d& p : world.target.TagCornersInRobot(tag)) {
      const Eigen::Vector3d p_camera = cam.pose_map_camera.inverse() * (Pose3FromPose2(robot) * p);
      Eigen::Vector2d uv;
      if (!Project(cam.intrinsics, p_camera, &uv) || !cam.intrinsics.InImage(uv)) continue;
      // Only faces turned toward the camera.
      const Eigen::Vector3d normal_map =
          Pose3FromPose2(robot).linear() * tag.pose_robot_tag.linear() * Eigen::Vector3d(0, 0, -1);
      if (normal_map.dot(cam.pose_map_camera.translation() - Pose3FromPose2(robot) * p) <= 0) {
        continue;
      }
      points_robot.push_back(p);
      pixels.push_back(uv);
      graph.AddCornerObservation(0, 1, 2, cam.intrinsics, p, uv, 0.5);
    }
  }
  ASSERT_GE(points_robot.size(), 8u);
  std::map<int, Eigen::MatrixXd> covariances;
  std::string error;
  ASSERT_TRUE(graph.ComputeCovariances({1}, &covariances, &error)) << error;
  const Matrix6d smoother = TangentToRightPerturbation(cam.pose_map_camera, covariances[1]);

  // The PnP in the robot frame, started at the truth; its covariance is over
  // the right perturbation of T_robot_camera, whose rotation part equals
  // T_map_camera's and whose translation part rotates by R_map_robot.
  const Pose3 robot_camera = Pose3FromPose2(robot).inverse() * cam.pose_map_camera;
  const camnet::PoseSolution pnp =
      camnet::SolveCameraPose(cam.intrinsics, points_robot, pixels, 0.5, {robot_camera});
  ASSERT_TRUE(pnp.converged) << pnp.message;
  Matrix6d g = Matrix6d::Identity();
  g.topLeftCorner<3, 3>() = Pose3FromPose2(robot).linear();
  const Matrix6d expected = g * pnp.covariance * g.transpose();
  EXPECT_TRUE(smoother.isApprox(expected, 1e-6)) << smoother << "\n\n" << expected;
}

// ------------------------------------------------------- the comparisons

TEST(Crosscheck, ThresholdsAreTheChiSquareQuantilesOfThreeSigma) {
  EXPECT_NEAR(ThreeSigmaThreshold(6), 20.06, 0.01);
  EXPECT_NEAR(ThreeSigmaThreshold(3), 14.16, 0.01);
}

TEST(Crosscheck, CameraDifferenceUsesTheSumOfBothCovariances) {
  const Pose3 ekf = LookAt(Eigen::Vector3d(1, 2, 2.5), Eigen::Vector3d(3, 2, 1));
  Pose3 smoother = ekf;
  smoother.translation() += Eigen::Vector3d(0.03, 0.0, 0.0);
  const Matrix6d p = Matrix6d::Identity() * 1e-4;
  CameraComparison c = CompareCameras("cam", ekf, p, smoother, p);
  EXPECT_NEAR(c.position_difference_m, 0.03, 1e-12);
  EXPECT_NEAR(c.rotation_difference_rad, 0.0, 1e-12);
  EXPECT_NEAR(c.mahalanobis_sq, 0.03 * 0.03 / 2e-4, 1e-9);  // 4.5
  EXPECT_FALSE(c.flagged);
  // 10 cm along the same axis: 50 > 20.06.
  smoother.translation() = ekf.translation() + Eigen::Vector3d(0.1, 0.0, 0.0);
  c = CompareCameras("cam", ekf, p, smoother, p);
  EXPECT_NEAR(c.mahalanobis_sq, 50.0, 1e-9);
  EXPECT_TRUE(c.flagged);
  // A rotation about the camera's own x axis (the right perturbation).
  smoother = ekf;
  smoother.linear() = ekf.linear() * Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitX()).matrix();
  c = CompareCameras("cam", ekf, p, smoother, p);
  EXPECT_NEAR(c.difference[3], 0.02, 1e-12);
  EXPECT_NEAR(c.mahalanobis_sq, 0.02 * 0.02 / 2e-4, 1e-9);
}

TEST(Crosscheck, TrajectoryAtInterpolatesAndMarksTheTimesOutsideItsSpan) {
  const std::vector<std::pair<double, Pose2>> t = {{1.0, Pose2(0, 0, 3.0)},
                                                   {2.0, Pose2(1, 2, -3.0)}};
  std::vector<bool> outside;
  const std::vector<Pose2> p = TrajectoryAt(t, {0.5, 1.0, 1.5, 2.5}, &outside);
  EXPECT_EQ(outside, (std::vector<bool>{true, false, false, true}));
  // The shortest way from 3.0 to -3.0 rad passes through pi.
  EXPECT_TRUE(Pose2Near(Pose2(0.5, 1.0, 3.0 + (2 * M_PI - 6.0) / 2), p[2], 1e-12, 1e-12));
  EXPECT_TRUE(Pose2Near(t.back().second, p[3], 0, 0));
}

TEST(Crosscheck, PoseDifferencesAgainstTheMarginalsAndTheTrajectorysNoise) {
  RunLogSmootherSummary s;
  for (int k = 0; k < 3; ++k) {
    SmoothedKeyframe kf;
    kf.odometry_index = static_cast<size_t>(2 * k);
    kf.time_s = 2.0 * k;
    kf.pose_map_robot = Pose2(1.0 * k, 0.1, 0.0);  // 10 cm off the trajectory in y
    kf.covariance = Eigen::Matrix3d::Identity() * 1e-4;
    s.keyframes.push_back(kf);
  }
  s.keyframes[1].covariance.reset();
  const std::vector<std::pair<double, Pose2>> trajectory = {{0.0, Pose2(0, 0, 0)},
                                                            {4.0, Pose2(2, 0, 0)}};
  const std::vector<double> times = {0, 1, 2, 3, 4};
  const TrajectoryComparison exact = CompareTrajectory(s, trajectory, times, std::nullopt);
  ASSERT_EQ(exact.poses.size(), 3u);
  EXPECT_NEAR(exact.translation_mean_m, 0.1, 1e-12);
  EXPECT_NEAR(*exact.poses[0].mahalanobis_sq, 100.0, 1e-9);  // 0.1^2 / 1e-4
  EXPECT_FALSE(exact.poses[1].mahalanobis_sq.has_value());
  EXPECT_EQ(exact.with_covariance, 2);
  EXPECT_EQ(exact.flagged, 2);
  // With a noisy trajectory the later poses count as less certain: the
  // random walk of its Table 5.6 noise from the first ODOM stamp.
  OdometryNoise noisy;
  noisy.alphas = {0.0, 0.0, 0.04, 0.0};  // 20 % translation noise per increment
  const TrajectoryComparison walk = CompareTrajectory(s, trajectory, times, noisy);
  EXPECT_NEAR(*walk.poses[0].mahalanobis_sq, 100.0, 1e-9);
  // Four 0.5 m increments: 4 * 0.04 * 0.25 = 0.04 m^2 along x, none across.
  EXPECT_NEAR(*walk.poses[2].mahalanobis_sq, 100.0, 1e-6);
  s.keyframes[2].pose_map_robot = Pose2(2.1, 0.0, 0.0);  // now off along x
  const TrajectoryComparison along = CompareTrajectory(s, trajectory, times, noisy);
  EXPECT_NEAR(*along.poses[2].mahalanobis_sq, 0.01 / (1e-4 + 0.04), 1e-6);
}

// ------------------------------------------------ the hospital demo drive

struct Estimates {
  std::map<std::string, Pose3> poses;
  std::map<std::string, Matrix6d> covariances;
};

struct Demo {
  World world;
  RunLog log;
  std::vector<std::pair<double, Pose2>> truth;
};

// The README's demo drive (demo_path.txt, seed 1) without the laser.
const Demo& DemoRun() {
  static const Demo demo = [] {
    Demo d;
    d.world = io::ReadWorldFile(DataPath("worlds/hospital/world.yaml"));
    sim::SimulatorOptions options;
    options.simulate_laser = false;
    sim::Simulator simulator(d.world, options, 1);
    simulator.DrivePath(io::ReadPathFile(DataPath("worlds/hospital/demo_path.txt")));
    d.log = simulator.log();
    for (const TruePose& t : d.log.true_poses) d.truth.emplace_back(t.time_s, t.pose_map_robot);
    return d;
  }();
  return demo;
}

// The run's true trajectory with a Table 5.6 random walk of 'noise' per
// step: what a laser SLAM trajectory is like (centimetres over the drive).
std::vector<std::pair<double, Pose2>> LaserLikeTrajectory(const Demo& d,
                                                          const OdometryNoise& noise) {
  Rng rng(7);
  std::vector<std::pair<double, Pose2>> out{d.truth.front()};
  for (size_t k = 1; k < d.truth.size(); ++k) {
    out.emplace_back(d.truth[k].first, SampleIncrement(out.back().second, d.truth[k - 1].second,
                                                       d.truth[k].second, noise, rng));
  }
  return out;
}

OdometryNoise LaserNoise() {
  OdometryNoise n;
  n.alphas = {1e-5, 1e-7, 1e-4, 1e-6};
  return n;
}

Estimates RunEkf(const World& world, const RunLog& log, const OdometryNoise& motion) {
  camnet::CameraNetworkEkfOptions options;
  options.pixel_noise_stddev_px = world.pixel_noise_stddev_px;
  options.odometry_noise = motion;
  options.max_view_angle_rad = world.max_view_angle_rad;
  std::vector<camnet::NetworkCamera> cameras;
  for (const CameraSpec& c : world.cameras) {
    cameras.push_back({c.id, c.intrinsics, c.max_detection_range_m});
  }
  camnet::CameraNetworkEkf ekf(options, world.target, cameras, camnet::InitialPoseOfRunLog(log));
  camnet::FilterRunLog(log, &ekf);
  Estimates e;
  for (const std::string& id : ekf.MappedCameraIds()) {
    e.poses[id] = ekf.camera_pose(id);
    e.covariances[id] = ekf.camera_covariance(id);
  }
  return e;
}

RunLogSmootherSummary RunSmoother(const World& world, const RunLog& log, const Estimates& ekf,
                                  const OdometryNoise& motion,
                                  const TrajectoryConstraints* trajectory = nullptr) {
  RunLogSmootherOptions options;
  options.pixel_noise_stddev_px = world.pixel_noise_stddev_px;
  options.odometry_noise = motion;
  std::vector<SmootherCamera> cameras;
  for (const CameraSpec& c : world.cameras) {
    SmootherCamera sc{c.id, c.intrinsics, std::nullopt};
    if (ekf.poses.count(c.id) != 0) sc.initial_pose_map_camera = ekf.poses.at(c.id);
    cameras.push_back(sc);
  }
  return SmoothRunLog(log, world.target, cameras, options, trajectory);
}

double MedianPositionError(const std::map<std::string, Pose3>& estimates, const RunLog& log) {
  std::vector<double> e;
  for (const auto& [id, pose] : estimates) {
    e.push_back(camnet::CameraPoseError(pose, log.true_camera_poses.at(id)).head<3>().norm());
  }
  return SpreadOf(e).median;
}

std::map<std::string, Pose3> Poses(const RunLogSmootherSummary& s) {
  std::map<std::string, Pose3> out;
  for (const SmoothedCamera& c : s.cameras) {
    if (c.estimated) out[c.id] = c.pose_map_camera;
  }
  return out;
}

// Per camera EKF vs smoother, and the trajectory vs the smoother's keyframes.
struct Flags {
  int cameras = 0, poses = 0, compared_poses = 0;
  double max_camera_mahalanobis_sq = 0.0, max_pose_mahalanobis_sq = 0.0;
};
Flags Crosscheck(const Estimates& ekf, const RunLogSmootherSummary& s, const RunLog& log,
                 const std::vector<std::pair<double, Pose2>>& trajectory) {
  Flags f;
  for (const SmoothedCamera& c : s.cameras) {
    if (!c.covariance.has_value() || ekf.poses.count(c.id) == 0) continue;
    const CameraComparison cc = CompareCameras(c.id, ekf.poses.at(c.id), ekf.covariances.at(c.id),
                                               c.pose_map_camera, *c.covariance);
    f.cameras += cc.flagged ? 1 : 0;
    f.max_camera_mahalanobis_sq = std::max(f.max_camera_mahalanobis_sq, cc.mahalanobis_sq);
  }
  std::vector<double> times;
  for (const OdometryReading& o : log.odometry) times.push_back(o.time_s);
  const TrajectoryComparison t = CompareTrajectory(s, trajectory, times, LaserNoise());
  f.poses = t.flagged;
  f.compared_poses = t.with_covariance;
  f.max_pose_mahalanobis_sq = t.mahalanobis_sq_max;
  return f;
}

struct OdometryRun {
  Estimates ekf;
  RunLogSmootherSummary smoothed;
};
const OdometryRun& DemoOnWheelOdometry() {
  static const OdometryRun run = [] {
    const Demo& d = DemoRun();
    OdometryRun r;
    r.ekf = RunEkf(d.world, d.log, d.world.odometry_noise);
    r.smoothed = RunSmoother(d.world, d.log, r.ekf, d.world.odometry_noise);
    return r;
  }();
  return run;
}

// The target: on the simulated hospital run the smoother's camera
// errors are no larger than the EKF's (median). On this world's wheel
// odometry (alphas 0.03/0.005, heading sigma ~0.4 rad by the end, no loop
// through an already calibrated camera) both are metres off, the error of
// the odometry before each camera: the smoother can only relinearize.
TEST(RunLogSmootherHospital, MedianCameraErrorOnWheelOdometryIsNoLargerThanTheEkfs) {
  const Demo& d = DemoRun();
  const OdometryRun& r = DemoOnWheelOdometry();
  const RunLogSmootherSummary& s = r.smoothed;
  ASSERT_TRUE(s.solve.usable) << s.solve.full_report;
  EXPECT_EQ(s.solve.termination, "CONVERGENCE") << s.solve.message;
  EXPECT_TRUE(s.covariances_computed) << s.covariance_message;
  EXPECT_TRUE(s.skipped.empty());
  ASSERT_EQ(r.ekf.poses.size(), 10u);
  ASSERT_EQ(Poses(s).size(), 10u);
  // The noise model is right: a chi-square cost (corners and odometry
  // residuals minus the unknowns).
  const double dof = 2.0 * s.corner_factors + 3.0 * s.odometry_factors - s.solve.num_parameters;
  EXPECT_NEAR(s.solve.final_cost / dof, 1.0, 0.05);
  const double ekf = MedianPositionError(r.ekf.poses, d.log);
  const double smoother = MedianPositionError(Poses(s), d.log);
  std::cout << "wheel odometry: median camera position error EKF " << ekf << " m, smoother "
            << smoother << " m (" << s.solve.iterations << " iterations, " << s.solve.solve_time_s
            << " s)\n";
  EXPECT_LE(smoother, ekf);
}

// With an accurate motion input (a laser-like trajectory, centimetres) for
// both estimators, as `calibrate --trajectory` / `crosscheck --motion
// trajectory` give them, the cameras come out at centimetres, limited by the
// trajectory's own random walk that both estimators share: their medians
// agree within a centimetre, either may be the lower (measured over seeds
// 1-6: the smoother lower on 4), so this asserts the agreement, not an order.
TEST(RunLogSmootherHospital, WithAnAccurateTrajectoryBothCalibrateToCentimetresAndAgree) {
  const Demo& d = DemoRun();
  RunLog log = d.log;
  camnet::ReplaceOdometryWithTrajectory(LaserLikeTrajectory(d, LaserNoise()), &log);
  const Estimates ekf = RunEkf(d.world, log, LaserNoise());
  const RunLogSmootherSummary s = RunSmoother(d.world, log, ekf, LaserNoise());
  ASSERT_TRUE(s.solve.usable) << s.solve.full_report;
  for (const SmoothedCamera& c : s.cameras) EXPECT_EQ(c.initialization, "given") << c.id;
  const double ekf_error = MedianPositionError(ekf.poses, log);
  const double smoother_error = MedianPositionError(Poses(s), log);
  std::cout << "accurate trajectory: median camera position error EKF " << ekf_error
            << " m, smoother " << smoother_error << " m\n";
  EXPECT_LT(smoother_error, 0.1);
  EXPECT_NEAR(smoother_error, ekf_error, 0.01);
}

// The unbiased run: the EKF and the smoother agree within their stated
// uncertainty, and so do the smoother's keyframes and an (unbiased)
// laser-like trajectory: no flag.
TEST(RunLogSmootherHospital, UnbiasedOdometryRaisesNoFlag) {
  const Demo& d = DemoRun();
  const OdometryRun& r = DemoOnWheelOdometry();
  const Flags f = Crosscheck(r.ekf, r.smoothed, d.log, LaserLikeTrajectory(d, LaserNoise()));
  std::cout << "unbiased: max camera Mahalanobis^2 " << f.max_camera_mahalanobis_sq
            << ", max pose Mahalanobis^2 " << f.max_pose_mahalanobis_sq << " over "
            << f.compared_poses << " poses\n";
  EXPECT_GT(f.compared_poses, 100);
  EXPECT_EQ(f.cameras, 0);
  EXPECT_EQ(f.poses, 0);
}

// The same run with the wheel odometry 5 % long (a wrong wheel radius): the
// estimators believe the stated Table 5.6 noise, so the smoother's keyframes
// drift away from the laser trajectory by more than their marginals allow.
TEST(RunLogSmootherHospital, ScaleBiasedOdometryIsFlaggedAgainstTheLaserTrajectory) {
  const Demo& d = DemoRun();
  RunLog biased = d.log;
  Pose2 pose = d.log.odometry.front().pose_odom_robot;
  for (size_t k = 1; k < biased.odometry.size(); ++k) {
    const Pose2 step =
        Between(d.log.odometry[k - 1].pose_odom_robot, d.log.odometry[k].pose_odom_robot);
    pose = pose * Pose2(1.05 * step.x, 1.05 * step.y, step.yaw);
    biased.odometry[k].pose_odom_robot = pose;
  }
  const Estimates ekf = RunEkf(d.world, biased, d.world.odometry_noise);
  const RunLogSmootherSummary s = RunSmoother(d.world, biased, ekf, d.world.odometry_noise);
  ASSERT_TRUE(s.solve.usable) << s.solve.full_report;
  const Flags f = Crosscheck(ekf, s, biased, LaserLikeTrajectory(d, LaserNoise()));
  std::cout << "5 % scale bias: " << f.poses << " of " << f.compared_poses
            << " poses flagged, max pose Mahalanobis^2 " << f.max_pose_mahalanobis_sq << "\n";
  EXPECT_GE(f.poses, 10);
}

// ------------------------------------------------------------ bad input

TEST(RunLogSmoother, BadInputIsAnInputErrorOrASkippedDetectionWithItsReason) {
  const Demo& d = DemoRun();
  std::vector<SmootherCamera> cameras;
  for (const CameraSpec& c : d.world.cameras) cameras.push_back({c.id, c.intrinsics, std::nullopt});
  RunLogSmootherOptions options;
  EXPECT_TRUE(ThrowsInputError([&] { SmoothRunLog(RunLog(), d.world.target, cameras, options); },
                               {"no ODOM messages"}));
  std::vector<SmootherCamera> twice = cameras;
  twice.push_back(cameras.front());
  EXPECT_TRUE(ThrowsInputError([&] { SmoothRunLog(d.log, d.world.target, twice, options); },
                               {"'cam01' is listed twice"}));
  RunLogSmootherOptions bad = options;
  bad.keyframe_spacing_m = 0.0;
  EXPECT_TRUE(ThrowsInputError([&] { SmoothRunLog(d.log, d.world.target, cameras, bad); },
                               {"keyframe spacings"}));

  // The first 40 s (cam01 and cam02), with a detection of a camera the
  // smoother was not given, a tag not on the target and one outside the
  // image: each skipped, naming the detection and why.
  RunLog log;
  log.cameras = d.log.cameras;
  for (const RunLog::MessageRef& ref : d.log.order) {
    if (d.log.MessageTime(ref) > 40.0) break;
    if (ref.type == RunLog::MessageType::kOdometry) log.Add(d.log.odometry[ref.index]);
    if (ref.type == RunLog::MessageType::kDetection) log.Add(d.log.detections[ref.index]);
  }
  ASSERT_GT(log.detections.size(), 10u);
  TargetDetection stranger = log.detections.back();
  stranger.camera_id = "cam99";
  TargetDetection alien = log.detections.back();
  alien.tag_id = 42;
  TargetDetection outside = log.detections.back();
  outside.corners_px[2] = Eigen::Vector2d(5000.0, 10.0);
  const size_t first_bad = log.detections.size();
  log.Add(stranger);
  log.Add(alien);
  log.Add(outside);
  options.compute_covariances = false;
  const RunLogSmootherSummary s = SmoothRunLog(log, d.world.target, cameras, options);
  ASSERT_TRUE(s.solve.usable) << s.solve.message;
  ASSERT_EQ(s.skipped.size(), 3u);
  EXPECT_EQ(s.skipped[0].detection, first_bad);
  EXPECT_EQ(s.skipped[0].reason, "unknown_camera");
  EXPECT_EQ(s.skipped[1].reason, "unknown_tag");
  EXPECT_EQ(s.skipped[2].reason, "corner_outside_image");
  // Cameras without an initial estimate start from a PnP solve.
  int estimated = 0;
  for (const SmoothedCamera& c : s.cameras) {
    if (!c.estimated) continue;
    ++estimated;
    EXPECT_EQ(c.initialization, "pnp") << c.id;
    EXPECT_LT(c.final_rms_px, 1.0) << c.id;
  }
  EXPECT_GE(estimated, 2);
}

}  // namespace
}  // namespace sightline::smoother
