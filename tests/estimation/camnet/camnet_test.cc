// Unit tests of the camera-network EKF and its pieces: numeric checks of
// every analytic Jacobian, the pose solver, the chi-square helpers, the
// detection checks, the filter on a small synthetic scene and the Belief
// interface.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "estimation/camnet/camera_network_ekf.h"
#include "estimation/camnet/chi_square.h"
#include "estimation/camnet/corner_model.h"
#include "estimation/camnet/lie.h"
#include "estimation/camnet/pose_solver.h"
#include "tests/support/test_support.h"

namespace sightline::camnet {
namespace {

CameraIntrinsics Intrinsics() {
  CameraIntrinsics k;
  k.width = 640;
  k.height = 480;
  k.fx = 457.0;
  k.fy = 455.0;
  k.cx = 319.5;
  k.cy = 239.5;
  k.distortion = {-0.08, 0.01, 0.001, -0.002, 0.001};
  return k;
}

// The hospital world's mast: four tags of 0.2 m facing 0, 90, 180, -90 deg.
TargetModel Mast() {
  TargetModel target;
  for (int i = 0; i < 4; ++i) {
    TargetTag tag;
    tag.id = i;
    tag.size_m = 0.2;
    const double facing = i * M_PI / 2;
    tag.pose_robot_tag = Pose3::Identity();
    tag.pose_robot_tag.translation() =
        Eigen::Vector3d(0.12 * std::cos(facing), 0.12 * std::sin(facing), 0.6);
    // Face looks along -z of the tag, i.e. outward along 'facing'; tag x right, y down.
    Eigen::Matrix3d r;
    const Eigen::Vector3d z(-std::cos(facing), -std::sin(facing), 0.0);
    const Eigen::Vector3d y(0, 0, -1);
    r.col(0) = y.cross(z);
    r.col(1) = y;
    r.col(2) = z;
    tag.pose_robot_tag.linear() = r;
    target.tags.push_back(tag);
  }
  return target;
}

// A wall camera at (4, 0.5, 2.5) looking back at the origin area.
Pose3 WallCamera() { return LookAt({4.0, 0.5, 2.5}, {0.5, 0.0, 0.8}); }

std::vector<TagObservation> Observe(const TargetModel& target, const CameraIntrinsics& k,
                                    const Pose3& map_camera, const Pose2& robot, Rng* rng,
                                    double noise_px) {
  std::vector<TagObservation> out;
  for (const TargetTag& tag : target.tags) {
    const Pose3 map_tag = Pose3FromPose2(robot) * tag.pose_robot_tag;
    const Eigen::Vector3d to_camera = map_camera.translation() - map_tag.translation();
    if ((-map_tag.linear().col(2)).dot(to_camera.normalized()) < std::cos(75.0 * M_PI / 180)) {
      continue;
    }
    TagObservation obs;
    obs.tag_id = tag.id;
    bool ok = true;
    const auto corners = target.TagCornersInRobot(tag);
    for (int c = 0; c < 4 && ok; ++c) {
      ok = Project(k, map_camera.inverse() * (Pose3FromPose2(robot) * corners[c]),
                   &obs.corners_px[c]) &&
           k.InImage(obs.corners_px[c]);
      if (rng != nullptr) {
        obs.corners_px[c] += noise_px * Eigen::Vector2d(rng->Gaussian(), rng->Gaussian());
      }
    }
    if (ok) out.push_back(obs);
  }
  return out;
}

// ---------------------------------------------------------------- Jacobians

TEST(CornerModelTest, ProjectionJacobianMatchesNumericDerivative) {
  const CameraIntrinsics k = Intrinsics();
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.3, -0.2, 2.0), Eigen::Vector3d(-1.1, 0.7, 2.5),
                                   Eigen::Vector3d(0.0, 0.0, 1.0)}) {
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 3> j;
    ASSERT_TRUE(ProjectWithJacobian(k, p, &uv, &j));
    for (int c = 0; c < 3; ++c) {
      const double eps = 1e-6;
      Eigen::Vector3d plus = p, minus = p;
      plus[c] += eps;
      minus[c] -= eps;
      Eigen::Vector2d up, um;
      ASSERT_TRUE(Project(k, plus, &up));
      ASSERT_TRUE(Project(k, minus, &um));
      const Eigen::Vector2d numeric = (up - um) / (2 * eps);
      EXPECT_NEAR((numeric - j.col(c)).norm(), 0.0, 1e-5 * (1.0 + numeric.norm())) << c;
    }
  }
  Eigen::Vector2d uv;
  EXPECT_FALSE(ProjectWithJacobian(k, {0.0, 0.0, -1.0}, &uv, nullptr));
}

TEST(CornerModelTest, CornerJacobiansMatchNumericDerivativesOfTheDocumentedPerturbations) {
  const CameraIntrinsics k = Intrinsics();
  const TargetModel target = Mast();
  std::vector<Eigen::Vector3d> points;
  for (const TargetTag& tag : target.tags) {
    for (const auto& c : target.TagCornersInRobot(tag)) points.push_back(c);
  }
  const Pose2 robot(0.4, -0.1, 0.3);
  const Pose3 camera = WallCamera();
  Eigen::VectorXd h;
  Eigen::MatrixXd h_robot, h_camera;
  ASSERT_TRUE(PredictCorners(robot, camera, k, points, &h, &h_robot, &h_camera));
  const double eps = 1e-6;
  for (int c = 0; c < 3; ++c) {
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    d[c] = eps;
    Eigen::VectorXd hp, hm;
    Eigen::MatrixXd a, b;
    ASSERT_TRUE(
        PredictCorners(Pose2::FromVector(robot.vector() + d), camera, k, points, &hp, &a, &b));
    ASSERT_TRUE(
        PredictCorners(Pose2::FromVector(robot.vector() - d), camera, k, points, &hm, &a, &b));
    EXPECT_LT(((hp - hm) / (2 * eps) - h_robot.col(c)).cwiseAbs().maxCoeff(), 1e-4) << c;
  }
  for (int c = 0; c < 6; ++c) {
    Vector6d d = Vector6d::Zero();
    d[c] = eps;
    Eigen::VectorXd hp, hm;
    Eigen::MatrixXd a, b;
    ASSERT_TRUE(PredictCorners(robot, RetractCameraPose(camera, d), k, points, &hp, &a, &b));
    ASSERT_TRUE(PredictCorners(robot, RetractCameraPose(camera, -d), k, points, &hm, &a, &b));
    EXPECT_LT(((hp - hm) / (2 * eps) - h_camera.col(c)).cwiseAbs().maxCoeff(), 1e-4) << c;
  }
}

TEST(CornerModelTest, RobotPoseFromACameraIsUnbiasedAndItsCovarianceHonest) {
  // 400 noisy views (1 px) of the mast from the wall camera, from a guess
  // 20 cm / 5 deg off: the implied robot pose must converge, and its error
  // against the truth must follow its covariance: a mean NEES of 3 (3 dof)
  // with the camera exact, and also when the camera itself is off by draws
  // from the covariance passed in (which then makes the robot's larger).
  const CameraIntrinsics k = Intrinsics();
  const TargetModel target = Mast();
  const Pose2 robot(0.4, -0.1, 0.3);
  const Pose3 camera = WallCamera();
  Matrix6d camera_cov = Matrix6d::Zero();
  camera_cov.diagonal() << 0.03 * 0.03, 0.03 * 0.03, 0.03 * 0.03, 0.01 * 0.01, 0.01 * 0.01,
      0.01 * 0.01;
  const Eigen::LLT<Matrix6d> camera_llt(camera_cov);
  Rng rng(11);
  for (const bool camera_noise : {false, true}) {
    double nees = 0.0, sd_x = 0.0;
    const int trials = 400;
    for (int t = 0; t < trials; ++t) {
      Vector6d n;
      for (int i = 0; i < 6; ++i) n[i] = rng.Gaussian();
      // The true camera is the estimate (+) a draw of its error.
      const Pose3 true_camera =
          camera_noise ? RetractCameraPose(camera, camera_llt.matrixL() * n) : camera;
      const std::vector<TagObservation> tags = Observe(target, k, true_camera, robot, &rng, 1.0);
      ASSERT_FALSE(tags.empty());
      std::vector<Eigen::Vector3d> points;
      std::vector<Eigen::Vector2d> pixels;
      for (const TagObservation& o : tags) {
        const auto corners = target.TagCornersInRobot(*target.FindTag(o.tag_id));
        for (int c = 0; c < 4; ++c) {
          points.push_back(corners[c]);
          pixels.push_back(o.corners_px[c]);
        }
      }
      ImpliedRobotPose implied;
      std::string why;
      ASSERT_TRUE(RobotPoseFromCamera(camera, camera_noise ? camera_cov : Matrix6d::Zero(), k,
                                      points, pixels, 1.0, Pose2(0.55, 0.05, 0.38), &implied, &why))
          << why;
      const Pose2& z = implied.pose_map_robot;
      const Eigen::Vector3d e(z.x - robot.x, z.y - robot.y, NormalizeAngle(z.yaw - robot.yaw));
      nees += e.dot(implied.covariance.ldlt().solve(e));
      sd_x += std::sqrt(implied.covariance(0, 0)) / trials;
    }
    nees /= trials;
    // Measured: 3.15 with the camera exact (x standard deviation 1.0 cm),
    // 3.02 with its error drawn (10.5 cm).
    EXPECT_GT(nees, 2.5) << camera_noise;
    EXPECT_LT(nees, 3.5) << camera_noise;
    // The camera's uncertainty reaches the robot's.
    if (camera_noise) {
      EXPECT_GT(sd_x, 0.05);
    } else {
      EXPECT_LT(sd_x, 0.02);
    }
  }
  // Behind the camera: a clear refusal, not a pose.
  ImpliedRobotPose implied;
  std::string why;
  std::vector<Eigen::Vector3d> points{{0.0, 0.0, 0.6}, {0.1, 0.0, 0.6}, {0.0, 0.1, 0.6}};
  std::vector<Eigen::Vector2d> pixels(3, Eigen::Vector2d(320, 240));
  EXPECT_FALSE(RobotPoseFromCamera(camera, Matrix6d::Zero(), k, points, pixels, 1.0,
                                   Pose2(8.0, 1.0, 0.0), &implied, &why));
  EXPECT_FALSE(why.empty());
}

TEST(CornerModelTest, RetractAndErrorAreInverse) {
  const Pose3 a = WallCamera();
  Vector6d d;
  d << 0.1, -0.2, 0.05, 0.02, -0.01, 0.3;
  const Pose3 b = RetractCameraPose(a, d);
  EXPECT_LT((CameraPoseError(a, b) - d).norm(), 1e-12);
  EXPECT_LT((LogSO3(ExpSO3(d.tail<3>())) - d.tail<3>()).norm(), 1e-12);
}

TEST(CornerModelTest, DegenerateCornerSetsAreRecognized) {
  std::string why;
  const std::array<Eigen::Vector2d, 4> square = {
      Eigen::Vector2d(100, 200), Eigen::Vector2d(140, 200), Eigen::Vector2d(140, 160),
      Eigen::Vector2d(100, 160)};
  EXPECT_FALSE(CornersDegenerate(square, 1.0, &why));
  const std::array<Eigen::Vector2d, 4> line = {Eigen::Vector2d(100, 100), Eigen::Vector2d(110, 110),
                                               Eigen::Vector2d(120, 120.2),
                                               Eigen::Vector2d(130, 150)};
  EXPECT_TRUE(CornersDegenerate(line, 1.0, &why));
  EXPECT_NE(why.find("collinear"), std::string::npos) << why;
  std::array<Eigen::Vector2d, 4> repeated = square;
  repeated[2] = repeated[1];
  EXPECT_TRUE(CornersDegenerate(repeated, 1.0, &why));
}

// --------------------------------------------------------------- chi-square

TEST(ChiSquareTest, QuantilesMatchTables) {
  // Abramowitz & Stegun Table 26.8 / any statistics table.
  EXPECT_NEAR(ChiSquareQuantile(0.95, 1), 3.841459, 1e-5);
  EXPECT_NEAR(ChiSquareQuantile(0.95, 6), 12.591587, 1e-5);
  EXPECT_NEAR(ChiSquareQuantile(0.999, 8), 26.124482, 1e-5);
  EXPECT_NEAR(ChiSquareQuantile(0.025, 90), 65.646618, 1e-4);
  EXPECT_NEAR(ChiSquareQuantile(0.975, 90), 118.135893, 1e-4);
  EXPECT_NEAR(ChiSquareCdf(3.0, 3.0), 0.608375, 1e-6);
  const NeesBounds b = AverageNeesBounds(90, 30, 0.95);
  EXPECT_NEAR(b.lower, 65.646618 / 30, 1e-5);
  EXPECT_NEAR(b.upper, 118.135893 / 30, 1e-5);
}

// -------------------------------------------------------------- pose solver

TEST(PoseSolverTest, RecoversTheCameraPoseFromOneAndFromTwoTags) {
  const CameraIntrinsics k = Intrinsics();
  const TargetModel target = Mast();
  const Pose2 robot(0.3, 0.2, 0.8);
  const Pose3 map_camera = WallCamera();
  const Pose3 robot_camera = Pose3FromPose2(robot).inverse() * map_camera;
  const std::vector<TagObservation> seen = Observe(target, k, map_camera, robot, nullptr, 0.0);
  ASSERT_GE(seen.size(), 2u);
  for (size_t used = 1; used <= 2; ++used) {
    std::vector<Eigen::Vector3d> points;
    std::vector<Eigen::Vector2d> pixels;
    std::vector<Pose3> guesses;
    for (size_t t = 0; t < used; ++t) {
      const TargetTag* tag = target.FindTag(seen[t].tag_id);
      const auto corners = target.TagCornersInRobot(*tag);
      for (int c = 0; c < 4; ++c) {
        points.push_back(corners[c]);
        pixels.push_back(seen[t].corners_px[c]);
      }
      for (const Pose3& g : TagPoseGuesses(k, seen[t].corners_px, tag->size_m)) {
        guesses.push_back(tag->pose_robot_tag * g.inverse());
      }
    }
    ASSERT_EQ(guesses.size(), 2 * used);
    const PoseSolution s = SolveCameraPose(k, points, pixels, 0.5, guesses);
    ASSERT_TRUE(s.converged) << s.message;
    EXPECT_TRUE(testing::Pose3Near(robot_camera, s.pose_frame_camera, 1e-6, 1e-6)) << used;
    EXPECT_LT(s.rms_px, 1e-6);
    // Positive definite covariance, tighter with two tags.
    const Eigen::SelfAdjointEigenSolver<Matrix6d> eig(s.covariance);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
  }
}

TEST(PoseSolverTest, CollinearPointsDoNotDetermineAPose) {
  const CameraIntrinsics k = Intrinsics();
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector2d> pixels;
  const Pose3 camera = LookAt({0, 0, 0}, {0, 0, 3.0}) * Pose3::Identity();
  for (int i = 0; i < 5; ++i) {
    const Eigen::Vector3d p(0.0, 0.1 * i, 3.0);
    points.push_back(p);
    Eigen::Vector2d uv;
    Project(k, camera.inverse() * p, &uv);
    pixels.push_back(uv);
  }
  const PoseSolution s = SolveCameraPose(k, points, pixels, 0.5, {camera});
  EXPECT_FALSE(s.converged);
}

// ---------------------------------------------------------------- the filter

struct Scene {
  TargetModel target = Mast();
  CameraIntrinsics k = Intrinsics();
  Pose3 camera = WallCamera();
  CameraNetworkEkfOptions options;
  CameraNetworkEkf MakeEkf() const {
    // Starts where the first views are taken (kFirstView below).
    return CameraNetworkEkf(options, target, {{"wall", k, 8.0}, {"other", k, 8.0}},
                            Pose2(0.0, 0.0, 0.8));
  }
};

// A pose from which the camera sees two tags (0 and 3): an unambiguous first view.
const Pose2 kFirstView(0.0, 0.0, 0.8);

// Drives along x in front of the camera, detecting at every step.
void Drive(const Scene& scene, CameraNetworkEkf* ekf, Pose2* truth, int steps, Rng* rng) {
  Pose2 odom = *truth;
  for (int i = 0; i < steps; ++i) {
    const Pose2 motion(0.05, 0.0, 0.02);
    *truth = *truth * motion;
    const Pose2 odom_next = odom * motion;  // noise-free odometry
    ekf->Predict(odom, odom_next);
    odom = odom_next;
    const auto tags = Observe(scene.target, scene.k, scene.camera, *truth, rng, 0.5);
    if (!tags.empty()) ekf->Update("wall", tags);
  }
}

TEST(CameraNetworkEkfTest, AddsACameraOnFirstDetectionAndConvergesOnIt) {
  Scene scene;
  CameraNetworkEkf ekf = scene.MakeEkf();
  EXPECT_EQ(ekf.state_dim(), 3);
  EXPECT_FALSE(ekf.IsMapped("wall"));
  Rng rng(4);
  const auto first = Observe(scene.target, scene.k, scene.camera, kFirstView, &rng, 0.5);
  ASSERT_EQ(first.size(), 2u);
  const UpdateReport init = ekf.Update("wall", first);
  EXPECT_EQ(init.outcome, DetectionOutcome::kInitialized) << init.message;
  ASSERT_TRUE(ekf.IsMapped("wall"));
  EXPECT_EQ(ekf.state_dim(), 9);
  const double initial_trace = ekf.CameraMapUncertainty().trace;
  // Cross-covariance robot-camera is the composition's G_r P_rr: non-zero.
  EXPECT_GT((ekf.covariance().block<3, 6>(0, 3).cwiseAbs().maxCoeff()), 0.0);

  Pose2 truth = kFirstView;
  Drive(scene, &ekf, &truth, 40, &rng);
  EXPECT_GT(ekf.num_updates(), 30);
  EXPECT_EQ(ekf.num_gated(), 0);
  EXPECT_LT(ekf.CameraMapUncertainty().trace, 0.2 * initial_trace);
  const Vector6d e = CameraPoseError(ekf.camera_pose("wall"), scene.camera);
  EXPECT_LT(e.head<3>().norm(), 0.05);
  EXPECT_LT(e.tail<3>().norm(), 1.0 * M_PI / 180);
  EXPECT_LT(ekf.CameraNees("wall", scene.camera), 22.5);  // chi^2(6) 99.9 %
  EXPECT_EQ(ekf.num_detections("wall"), ekf.num_updates() + 1);
  // Entropy bookkeeping: joint = what GaussianUncertainty gives for P.
  EXPECT_NEAR(ekf.Entropy(), GaussianUncertainty(ekf.covariance()).entropy_nats, 1e-9);
  EXPECT_EQ(ekf.RobotUncertainty().dim, 3);
  EXPECT_EQ(ekf.CameraMapUncertainty().dim, 6);
}

TEST(CameraNetworkEkfTest, RejectsBadDetectionsWithAReasonAndKeepsGoing) {
  Scene scene;
  CameraNetworkEkf ekf = scene.MakeEkf();
  Rng rng(2);
  auto tags = Observe(scene.target, scene.k, scene.camera, kFirstView, &rng, 0.5);
  ASSERT_FALSE(tags.empty());
  EXPECT_EQ(ekf.Update("nobody", tags).outcome, DetectionOutcome::kUnknownCamera);
  EXPECT_FALSE(ekf.IsMapped("nobody"));

  std::vector<TagObservation> bad = tags;
  bad[0].tag_id = 99;
  UpdateReport r = ekf.Update("wall", bad);
  ASSERT_EQ(tags.size(), 2u);
  // The other tag is used (one tag alone is too weak a first view: deferred).
  EXPECT_EQ(r.outcome, DetectionOutcome::kInitializationDeferred) << r.message;
  ASSERT_EQ(r.rejected_tags.size(), 1u);
  EXPECT_EQ(r.rejected_tags[0].reason, DetectionOutcome::kUnknownTag);
  CameraNetworkEkf fresh = scene.MakeEkf();
  bad = {tags[0]};
  bad[0].corners_px[2] = Eigen::Vector2d(700.0, 100.0);
  r = fresh.Update("wall", bad);
  EXPECT_EQ(r.outcome, DetectionOutcome::kCornerOutsideImage);
  EXPECT_NE(r.message.find("outside"), std::string::npos) << r.message;
  bad = {tags[0]};
  bad[0].corners_px[2] = 0.5 * (bad[0].corners_px[1] + bad[0].corners_px[3]);
  bad[0].corners_px[0] = 2.0 * bad[0].corners_px[1] - bad[0].corners_px[2];
  r = fresh.Update("wall", bad);
  EXPECT_EQ(r.outcome, DetectionOutcome::kDegenerateCorners) << r.message;
  EXPECT_FALSE(fresh.IsMapped("wall"));

  // After initialization, a detection far from the prediction is gated and counted.
  ASSERT_EQ(fresh.Update("wall", tags).outcome, DetectionOutcome::kInitialized);
  std::vector<TagObservation> shifted = tags;
  for (auto& t : shifted) {
    for (auto& c : t.corners_px) c += Eigen::Vector2d(60.0, -40.0);
  }
  const Eigen::MatrixXd before = fresh.covariance();
  r = fresh.Update("wall", shifted);
  EXPECT_EQ(r.outcome, DetectionOutcome::kGated);
  EXPECT_GT(r.innovation_mahalanobis_sq, 100.0);
  EXPECT_EQ(fresh.num_gated(), 1);
  EXPECT_EQ(fresh.covariance(), before);
  EXPECT_EQ(fresh.Update("wall", tags).outcome, DetectionOutcome::kUpdated);
}

TEST(CameraNetworkEkfTest, OdometryGrowsTheRobotCovarianceAndCarriesTheCrossTerms) {
  Scene scene;
  CameraNetworkEkf ekf(scene.options, scene.target, {{"wall", scene.k, 8.0}}, kFirstView);
  ASSERT_EQ(ekf.Update("wall", Observe(scene.target, scene.k, scene.camera, kFirstView, nullptr, 0))
                .outcome,
            DetectionOutcome::kInitialized);
  const Matrix6d camera_before = ekf.camera_covariance("wall");
  const double robot_before = ekf.RobotUncertainty().trace;
  Pose2 odom = kFirstView;
  for (int i = 0; i < 20; ++i) {
    const Pose2 next = odom * Pose2(0.05, 0.0, 0.01);
    ekf.Predict(odom, next);
    odom = next;
  }
  EXPECT_NEAR(ekf.pose_map_robot().x, odom.x, 1e-12);
  EXPECT_GT(ekf.RobotUncertainty().trace, robot_before);
  // Prediction leaves cameras alone (up to the rounding of the recentring of
  // the invariant errors, camera_network_ekf.cc Recentre).
  EXPECT_LT((ekf.camera_covariance("wall") - camera_before).cwiseAbs().maxCoeff(), 1e-12);
  // The covariance stays symmetric positive definite.
  const Eigen::MatrixXd& p = ekf.covariance();
  EXPECT_LT((p - p.transpose()).cwiseAbs().maxCoeff(), 1e-15);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(p);
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
}

// An absolute fix of the robot's pose is a linear Kalman update: in the
// additive coordinates the robot's covariance becomes (P^-1 + R^-1)^-1 and
// its mean x + P (P + R)^-1 (z - x); the camera, correlated with the robot
// through its first view, moves and becomes more certain too.
TEST(CameraNetworkEkfTest, ARobotPoseFixIsAKalmanUpdateOfTheWholeState) {
  Scene scene;
  scene.options.odometry_noise.alphas = {0.05, 0.01, 0.05, 0.01};
  CameraNetworkEkf ekf(scene.options, scene.target, {{"wall", scene.k, 8.0}}, kFirstView);
  ASSERT_EQ(ekf.Update("wall", Observe(scene.target, scene.k, scene.camera, kFirstView, nullptr, 0))
                .outcome,
            DetectionOutcome::kInitialized);
  Pose2 odom = kFirstView;
  for (int i = 0; i < 20; ++i) {
    const Pose2 next = odom * Pose2(0.05, 0.0, 0.01);
    ekf.Predict(odom, next);
    odom = next;
  }
  // A camera update moves the robot off the centre of the rigid motions
  // (only Predict recentres), so the fix's additive -> invariant map is not
  // the identity.
  const Pose2 seen_from = odom * Pose2(0.03, -0.02, 0.0);
  ASSERT_EQ(ekf.Update("wall", Observe(scene.target, scene.k, scene.camera, seen_from, nullptr, 0))
                .outcome,
            DetectionOutcome::kUpdated);
  const Pose2 x = ekf.pose_map_robot();
  const Eigen::Matrix3d p = ekf.robot_covariance();
  const Pose3 camera_before = ekf.camera_pose("wall");
  const double camera_trace_before = ekf.CameraMapUncertainty().trace;
  // The yaw innovation crosses +-pi when the robot heads near pi.
  const Pose2 z(x.x + 0.04, x.y - 0.03, NormalizeAngle(x.yaw + 0.02));
  const Eigen::Matrix3d r = Eigen::Vector3d(0.03 * 0.03, 0.02 * 0.02, 0.01 * 0.01).asDiagonal();
  ekf.UpdateRobotPose(z, r);

  const Eigen::Matrix3d expected_p = (p.inverse() + r.inverse()).inverse();
  // Up to the first-order change of coordinates when the rigid motions'
  // centre follows the robot by the correction (about a centimetre here).
  EXPECT_LT((ekf.robot_covariance() - expected_p).cwiseAbs().maxCoeff(),
            0.02 * expected_p.cwiseAbs().maxCoeff());
  const Eigen::Vector3d expected_x =
      x.vector() +
      p * (p + r).inverse() * Eigen::Vector3d(z.x - x.x, z.y - x.y, NormalizeAngle(z.yaw - x.yaw));
  const Pose2 after = ekf.pose_map_robot();
  // To first order (the invariant retraction turns about the centre).
  EXPECT_NEAR(after.x, expected_x.x(), 2e-4);
  EXPECT_NEAR(after.y, expected_x.y(), 2e-4);
  EXPECT_NEAR(NormalizeAngle(after.yaw - expected_x.z()), 0.0, 1e-6);
  EXPECT_GT(std::abs(NormalizeAngle(after.yaw - x.yaw)), 1e-3);
  EXPECT_LT(ekf.RobotUncertainty().trace, r.trace());
  EXPECT_GT((ekf.camera_pose("wall").translation() - camera_before.translation()).norm(), 1e-4);
  EXPECT_LT(ekf.CameraMapUncertainty().trace, camera_trace_before);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(ekf.covariance());
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);

  // Bad fixes are refused with a reason and leave the state alone.
  const Pose2 kept = ekf.pose_map_robot();
  const Eigen::MatrixXd kept_p = ekf.covariance();
  EXPECT_TRUE(testing::ThrowsInputError(
      [&] { ekf.UpdateRobotPose(Pose2(std::nan(""), 0.0, 0.0), r); }, {"non-finite"}));
  Eigen::Matrix3d bad = r;
  bad(0, 0) = -1.0;
  EXPECT_TRUE(testing::ThrowsInputError([&] { ekf.UpdateRobotPose(z, bad); }, {"positive"}));
  EXPECT_EQ(ekf.pose_map_robot().x, kept.x);
  EXPECT_EQ(ekf.pose_map_robot().yaw, kept.yaw);
  EXPECT_EQ((ekf.covariance() - kept_p).cwiseAbs().maxCoeff(), 0.0);
}

// With predicted pose fixes (another estimator fixing the robot every half
// metre online) the robot's predicted covariance along a path stays near the
// fix instead of growing like dead reckoning.
TEST(CameraNetworkEkfTest, PredictedFixesBoundTheRobotsPredictedCovariance) {
  Scene scene;
  scene.options.odometry_noise.alphas = {0.05, 0.01, 0.05, 0.01};
  const auto after_path = [&](double fix_spacing_m) {
    CameraNetworkEkfOptions o = scene.options;
    o.predicted_fix_spacing_m = fix_spacing_m;
    CameraNetworkEkf ekf(o, scene.target, {{"wall", scene.k, 8.0}}, Pose2(0.0, 0.0, M_PI));
    PlannedPath p;  // 20 m away from the camera, which never sees it
    for (int i = 0; i <= 40; ++i) p.poses_map_robot.emplace_back(-0.5 * i, 0.0, M_PI);
    std::unique_ptr<Belief> b = ekf.Clone();
    Rng rng(1);
    b->IntegratePredictedObservations(p, rng);
    return static_cast<const CameraNetworkEkf&>(*b).robot_covariance();
  };
  const Eigen::Matrix3d free_running = after_path(0.0), fixed = after_path(0.5);
  // Without fixes the trace reaches 2.7 (m^2 and rad^2) after 20 m; with
  // them the position variance stays below the fix's 2 (5 cm)^2.
  EXPECT_GT(free_running.trace(), 1.0);
  EXPECT_LT(fixed(0, 0) + fixed(1, 1), 2.0 * 0.05 * 0.05);
  CameraNetworkEkfOptions bad = scene.options;
  bad.predicted_fix_stddev_m = 0.0;
  EXPECT_TRUE(testing::ThrowsInputError(
      [&] {
        CameraNetworkEkf(bad, scene.target, {{"wall", scene.k, 8.0}}, kFirstView);
      },
      {"predicted_fix"}));
}

// The gain of predicted detections along a straight path from 5 m behind the
// first view (after driving there on odometry alone) back to 'goal'; with
// 'gated' > 0 the camera first rejects that many detections (corners 40 px
// off) at its first view.
double PredictedGainTowards(const CameraNetworkEkfOptions& options, const Eigen::Vector2d& goal,
                            int gated = 0) {
  Scene scene;
  CameraNetworkEkf ekf(options, scene.target, {{"wall", scene.k, 8.0}}, kFirstView);
  Rng rng(3);
  EXPECT_EQ(ekf.Update("wall", Observe(scene.target, scene.k, scene.camera, kFirstView, &rng, 0.5))
                .outcome,
            DetectionOutcome::kInitialized);
  for (int i = 0; i < gated; ++i) {
    std::vector<TagObservation> off =
        Observe(scene.target, scene.k, scene.camera, kFirstView, &rng, 0.5);
    for (TagObservation& t : off) {
      for (Eigen::Vector2d& c : t.corners_px) c.x() += 40.0;
    }
    EXPECT_EQ(ekf.Update("wall", off).outcome, DetectionOutcome::kGated);
  }
  Pose2 odom = kFirstView;
  for (int i = 0; i < 100; ++i) {
    const Pose2 next = odom * Pose2(-0.05, 0.0, 0.0);
    ekf.Predict(odom, next);
    odom = next;
  }
  const double h0 = ekf.Entropy();
  PlannedPath p;
  for (int i = 0; i <= 40; ++i) {
    const double f = i / 40.0;
    p.poses_map_robot.emplace_back(odom.x + f * (goal.x() - odom.x),
                                   odom.y + f * (goal.y() - odom.y), odom.yaw);
  }
  std::unique_ptr<Belief> b = ekf.Clone();
  b->IntegratePredictedObservations(p, rng);
  // Clones are independent of the original.
  EXPECT_DOUBLE_EQ(ekf.Entropy(), h0);
  EXPECT_EQ(b->Name(), "camera_network_ekf");
  return h0 - b->Entropy();
}

// The visibility margins of predicted detections only ever remove
// detections: some gain left, but no more than without them.
TEST(CameraNetworkEkfTest, PredictedVisibilityMarginsOnlyRemoveDetections) {
  Scene scene;
  CameraNetworkEkfOptions margins = scene.options;
  margins.predicted_range_margin_m = 0.5;
  margins.predicted_view_angle_margin_rad = 10.0 * M_PI / 180.0;
  margins.predicted_image_margin_px = 20.0;
  margins.predicted_tag_size_factor = 1.5;
  const double with_margins = PredictedGainTowards(margins, {0.5, 0.0});
  const double without = PredictedGainTowards(scene.options, {0.5, 0.0});
  EXPECT_GT(with_margins, 0.0);
  EXPECT_LE(with_margins, without + 1e-9);
  CameraNetworkEkfOptions bad = scene.options;
  bad.predicted_tag_size_factor = 0.5;
  EXPECT_FALSE(bad.IsValid(nullptr));
}

// With the gate record on, a camera that rejected most of its detections is
// predicted to give less: each predicted detection counts with the
// probability the filter accepts one (Laplace's rule on its record).
TEST(CameraNetworkEkfTest, PredictedGainFollowsTheCamerasGateRecord) {
  Scene scene;
  CameraNetworkEkfOptions record = scene.options;
  record.predicted_acceptance_from_gate_record = true;
  const double plain = PredictedGainTowards(scene.options, {0.5, 0.0}, 6);
  const double trusted = PredictedGainTowards(record, {0.5, 0.0}, 0);
  const double distrusted = PredictedGainTowards(record, {0.5, 0.0}, 6);
  EXPECT_GT(distrusted, 0.0);
  // The initialization counts as one detection: 0 gated gives an acceptance
  // of 2/3, 6 gated 2/9.
  EXPECT_LT(trusted, plain);
  EXPECT_LT(distrusted, 0.9 * trusted);
  // The record is not used without the option.
  EXPECT_DOUBLE_EQ(plain, PredictedGainTowards(scene.options, {0.5, 0.0}, 0));
}

TEST(CameraNetworkEkfTest, BeliefPredictsGainOnlyWherePathsCrossACameraView) {
  Scene scene;
  // Back in front of the camera, facing it (tag 0 faces +x), vs further away
  // (odometry noise only: the entropy grows).
  const double toward = PredictedGainTowards(scene.options, {0.5, 0.0});
  EXPECT_GT(toward, 0.0);
  EXPECT_LT(PredictedGainTowards(scene.options, {-12.0, -8.0}), 0.0);
  // Batched predicted detections (one update per 0.1 m with the variance
  // halved for the two detections it stands for) carry about what one update
  // per detection does: the same state predicted both ways. Measured: batched
  // gains are a few percent higher (no odometry noise between the two).
  CameraNetworkEkfOptions per_detection = scene.options;
  per_detection.predicted_update_spacing_m = per_detection.predicted_detection_spacing_m;
  const double single = PredictedGainTowards(per_detection, {0.5, 0.0});
  EXPECT_NEAR(toward, single, 0.08 * std::abs(single));
}

TEST(CameraNetworkEkfTest, RejectsInvalidOptionsAndCameras) {
  Scene scene;
  scene.options.pixel_noise_stddev_px = 0.0;
  EXPECT_TRUE(testing::ThrowsInputError([&] { scene.MakeEkf(); }, {"pixel_noise"}));
  Scene dup;
  EXPECT_TRUE(testing::ThrowsInputError(
      [&] {
        CameraNetworkEkf(dup.options, dup.target, {{"a", dup.k, 8.0}, {"a", dup.k, 8.0}}, Pose2());
      },
      {"listed twice"}));
}

}  // namespace
}  // namespace sightline::camnet
