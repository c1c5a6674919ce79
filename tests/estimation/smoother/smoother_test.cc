// Unit tests of the pose-graph smoother on small synthetic problems: the
// manifolds, the analytic Jacobians, both edge costs on a hand-computed edge,
// graphs with a known optimum, gauge, covariances, robust losses, the camera
// factors, and malformed input.
#include <ceres/manifold_test_utils.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "estimation/smoother/chordal.h"
#include "estimation/smoother/factors.h"
#include "estimation/smoother/g2o_mode.h"
#include "estimation/smoother/manifolds.h"
#include "estimation/smoother/pose_graph.h"
#include "frontends/io/g2o.h"
#include "tests/support/test_support.h"

namespace sightline::smoother {
namespace {

using sightline::testing::Pose2Near;
using sightline::testing::Pose3Near;
using sightline::testing::ThrowsInputError;
using sightline::testing::WriteScratchFile;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

Eigen::Matrix3d TestInformation2() {
  Eigen::Matrix3d o;
  o << 4, 1, 0.5, 1, 3, 0.2, 0.5, 0.2, 2;
  return o;
}

Matrix6d TestInformation3() {
  Matrix6d o = Matrix6d::Identity();
  o.diagonal() << 10, 20, 30, 400, 500, 600;
  o(0, 4) = o(4, 0) = 2.0;
  o(1, 2) = o(2, 1) = -3.0;
  return o;
}

Pose3 MakeTestPose3(double x, double y, double z, double roll, double pitch, double yaw) {
  Pose3 p = Pose3::Identity();
  p.linear() = RotationFromRpy(roll, pitch, yaw);
  p.translation() = Eigen::Vector3d(x, y, z);
  return p;
}

// ---------------------------------------------------------------- manifolds

TEST(Manifolds, Se2InvariantsHold) {
  using namespace ceres;  // the matchers of manifold_test_utils.h
  using Vector = Eigen::VectorXd;
  Se2Manifold manifold;
  const std::vector<std::array<double, 3>> points = {
      {0.0, 0.0, 0.0}, {1.5, -2.0, 3.1}, {-4.0, 0.3, -3.1}, {0.2, 0.1, 1.0}};
  for (const auto& p : points) {
    Vector x = Eigen::Map<const Eigen::Vector3d>(p.data());
    Vector y(3);
    y << p[0] - 0.7, p[1] + 0.4, NormalizeAngle(p[2] + 2.5);
    Vector delta(3);
    delta << 0.3, -0.2, 0.9;
    EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, x, delta, y, 1e-9);
  }
}

TEST(Manifolds, Se3InvariantsHold) {
  using namespace ceres;
  using Vector = Eigen::VectorXd;
  Se3Manifold manifold;
  for (const Pose3& p : {Pose3(Pose3::Identity()), MakeTestPose3(1, -2, 0.5, 0.3, -0.2, 2.0),
                         MakeTestPose3(-3, 0, 1, 3.0, 0.1, -1.0)}) {
    Vector x(7), y(7);
    x << p.translation(), Eigen::Quaterniond(p.rotation()).coeffs();
    const Pose3 q = p * MakeTestPose3(0.2, 0.3, -0.1, 0.4, 0.5, -0.6);
    y << q.translation(), Eigen::Quaterniond(q.rotation()).coeffs();
    Vector delta(6);
    delta << 0.1, -0.3, 0.2, 0.3, -0.1, 0.2;
    EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, x, delta, y, 1e-9);
  }
}

// ------------------------------------------------------ analytic Jacobians

// Central differences of 'cost' in its ambient parameters (the manifolds'
// PlusJacobian is the identity for SE(2), so ambient = tangent here).
void ExpectJacobiansMatchNumeric(const ceres::CostFunction& cost, std::vector<double*> params) {
  const int m = cost.num_residuals();
  const std::vector<int32_t>& sizes = cost.parameter_block_sizes();
  std::vector<std::vector<double>> analytic(sizes.size());
  std::vector<double*> jac(sizes.size());
  for (size_t b = 0; b < sizes.size(); ++b) {
    analytic[b].assign(m * sizes[b], 0.0);
    jac[b] = analytic[b].data();
  }
  std::vector<double> r(m), rp(m), rm(m);
  ASSERT_TRUE(cost.Evaluate(params.data(), r.data(), jac.data()));
  const double h = 1e-6;
  for (size_t b = 0; b < sizes.size(); ++b) {
    for (int k = 0; k < sizes[b]; ++k) {
      const double saved = params[b][k];
      params[b][k] = saved + h;
      ASSERT_TRUE(cost.Evaluate(params.data(), rp.data(), nullptr));
      params[b][k] = saved - h;
      ASSERT_TRUE(cost.Evaluate(params.data(), rm.data(), nullptr));
      params[b][k] = saved;
      for (int i = 0; i < m; ++i) {
        const double numeric = (rp[i] - rm[i]) / (2 * h);
        EXPECT_NEAR(analytic[b][i * sizes[b] + k], numeric, 1e-6 * (1 + std::abs(numeric)))
            << "block " << b << " parameter " << k << " residual " << i;
      }
    }
  }
}

TEST(Factors, RelativePose2AnalyticJacobianMatchesNumeric) {
  const RelativePose2Factor f(Pose2(0.9, 0.4, 0.2), TestInformation2());
  for (const auto& [a, b] :
       std::vector<std::pair<Pose2, Pose2>>{{Pose2(1, 2, 0.5), Pose2(1.8, 2.9, 0.9)},
                                            {Pose2(-3, 1, 3.0), Pose2(2, -1, -2.9)},
                                            {Pose2(0, 0, 0), Pose2(0, 0, 0)}}) {
    double pa[3] = {a.x, a.y, a.yaw}, pb[3] = {b.x, b.y, b.yaw};
    ExpectJacobiansMatchNumeric(f, {pa, pb});
  }
}

TEST(Factors, SeSyncPose2AnalyticJacobianMatchesNumeric) {
  const SeSyncPose2Factor f(Pose2(0.9, 0.4, 0.2), SeSyncWeights2(TestInformation2()));
  for (const auto& [a, b] : std::vector<std::pair<Pose2, Pose2>>{
           {Pose2(1, 2, 0.5), Pose2(1.8, 2.9, 0.9)}, {Pose2(-3, 1, 3.0), Pose2(2, -1, -2.9)}}) {
    double pa[3] = {a.x, a.y, a.yaw}, pb[3] = {b.x, b.y, b.yaw};
    ExpectJacobiansMatchNumeric(f, {pa, pb});
  }
}

// --------------------------------------------- the two costs, by hand

TEST(Costs, MahalanobisEdge2MatchesHandComputation) {
  // a = (1, 2, 0.5), b = (1.8, 2.9, 0.9), Z = (0.9, 0.4, 0.2):
  // e = [R(0.2)^T (R(0.5)^T (0.8, 0.9) - (0.9, 0.4)); 0.2]
  //   = [0.230142016, -0.040240415, 0.2],  e^T Omega e = 0.3210064127.
  // (The lower factor, e^T L^T L e, would give 0.3257252683.)
  PoseGraphSmoother s;
  s.AddPose2(0, Pose2(1, 2, 0.5));
  s.AddPose2(1, Pose2(1.8, 2.9, 0.9));
  s.AddRelativePose2(0, 1, Pose2(0.9, 0.4, 0.2), TestInformation2());
  EXPECT_NEAR(s.Cost(), 0.3210064126838891, 1e-12);
  const Eigen::Vector3d e = G2oError2(Pose2(1, 2, 0.5), Pose2(1.8, 2.9, 0.9), Pose2(0.9, 0.4, 0.2));
  EXPECT_NEAR(e[0], 0.23014201596637082, 1e-12);
  EXPECT_NEAR(e[1], -0.04024041465505489, 1e-12);
  EXPECT_NEAR(e[2], 0.2, 1e-12);
}

TEST(Costs, SeSyncEdge2MatchesHandComputation) {
  // kappa = Omega_33 = 2, tau = 2 / tr(Omega_tt^-1) = 2 / (7/11) = 22/7;
  // kappa ||R(0.9) - R(0.7)||_F^2 + tau ||(0.8, 0.9) - R(0.5) (0.9, 0.4)||^2 = 0.3310190982.
  const SeSyncWeights w = SeSyncWeights2(TestInformation2());
  EXPECT_DOUBLE_EQ(w.kappa, 2.0);
  EXPECT_NEAR(w.tau, 22.0 / 7.0, 1e-14);
  PoseGraphSmoother s;
  s.AddPose2(0, Pose2(1, 2, 0.5));
  s.AddPose2(1, Pose2(1.8, 2.9, 0.9));
  s.AddSeSyncRelativePose2(0, 1, Pose2(0.9, 0.4, 0.2), w);
  EXPECT_NEAR(s.Cost(), 0.3310190982219059, 1e-12);
}

TEST(Costs, Edge3MatchesHandComputation) {
  // b = a * (translation (1, 0, 0), rotation 0.1 rad about z), Z = identity,
  // Omega = diag(1..6). g2o error: [1, 0, 0, 0, 0, sin(0.05)] so
  // chi2 = 1 + 6 sin^2(0.05); SE-Sync: kappa = 3 / (2 (1/4 + 1/5 + 1/6)),
  // tau = 3 / (1 + 1/2 + 1/3), ||R_b - R_a||_F^2 = 8 sin^2(0.05).
  Matrix6d info = Matrix6d::Zero();
  info.diagonal() << 1, 2, 3, 4, 5, 6;
  const Pose3 a = MakeTestPose3(0.5, -1, 2, 0.3, 0.2, -0.4);
  const Pose3 b = a * MakeTestPose3(1, 0, 0, 0, 0, 0.1);
  for (G2oCost cost : {G2oCost::kMahalanobis, G2oCost::kSeSync}) {
    PoseGraphSmoother s;
    s.AddPose3(0, a);
    s.AddPose3(1, b);
    if (cost == G2oCost::kSeSync) {
      s.AddSeSyncRelativePose3(0, 1, Pose3::Identity(), SeSyncWeights3(info));
      EXPECT_NEAR(s.Cost(), 1.6849717579828452, 1e-12);
    } else {
      s.AddRelativePose3(0, 1, Pose3::Identity(), info);
      EXPECT_NEAR(s.Cost(), 1.0149875041659226, 1e-12);
    }
  }
}

// The SE-Sync SE(3) edge is evaluated with 6 residuals (the rotation term as
// sqrt(8 kappa) vec(q_E)); its cost must be the Frobenius form of Rosen et
// al. 2019 for any poses, rotations beyond 90 degrees (w < 0) included.
TEST(Costs, SeSyncEdge3EqualsTheFrobeniusFormForRandomPoses) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  Matrix6d info = Matrix6d::Zero();
  info.diagonal() << 4, 5, 6, 40, 50, 60;
  const SeSyncWeights w = SeSyncWeights3(info);
  int large = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Pose3 a = MakeTestPose3(u(rng), u(rng), u(rng), u(rng), u(rng), u(rng));
    const Pose3 b = MakeTestPose3(u(rng), u(rng), u(rng), u(rng), u(rng), u(rng));
    const Pose3 z = MakeTestPose3(u(rng), u(rng), u(rng), u(rng), u(rng), u(rng));
    PoseGraphSmoother s;
    s.AddPose3(0, a);
    s.AddPose3(1, b);
    s.AddSeSyncRelativePose3(0, 1, z, w);
    const Eigen::Matrix3d ra = a.rotation(), rb = b.rotation(), rz = z.rotation();
    const double expected =
        w.tau * (b.translation() - a.translation() - ra * z.translation()).squaredNorm() +
        w.kappa * (rb - ra * rz).squaredNorm();
    EXPECT_NEAR(s.Cost(), expected, 1e-9 * std::max(1.0, expected));
    large += Eigen::AngleAxisd(rz.transpose() * ra.transpose() * rb).angle() > M_PI / 2 ? 1 : 0;
  }
  EXPECT_GT(large, 20);
}

TEST(Costs, Mahalanobis3MatchesUpperCholeskyWeighting) {
  const Pose3 a = MakeTestPose3(0.5, -1, 2, 0.3, 0.2, -0.4);
  const Pose3 b = MakeTestPose3(1.5, -0.2, 2.3, 0.1, 0.25, 0.1);
  const Pose3 z = MakeTestPose3(0.8, 0.5, 0.1, -0.1, 0.0, 0.4);
  const Matrix6d info = TestInformation3();
  const Eigen::Matrix<double, 6, 1> e = G2oError3(a, b, z);
  PoseGraphSmoother s;
  s.AddPose3(0, a);
  s.AddPose3(1, b);
  s.AddRelativePose3(0, 1, z, info);
  EXPECT_NEAR(s.Cost(), e.dot(info * e), 1e-10 * e.dot(info * e));
}

// ------------------------------------------------ graphs with a known optimum

// A two-loop trajectory: 'n' poses on a circle plus loop closures i -> i+n/2.
std::vector<Pose2> CircleTruth(int n) {
  std::vector<Pose2> truth;
  for (int i = 0; i < n; ++i) {
    const double t = 2 * M_PI * i / n;
    truth.emplace_back(5 * std::cos(t), 3 * std::sin(t), t + M_PI / 2);
  }
  return truth;
}

io::G2oGraph NoiseFreeGraph2(const std::vector<Pose2>& truth, double init_noise, uint32_t seed) {
  io::G2oGraph g;
  g.dimension = 2;
  const int n = static_cast<int>(truth.size());
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, init_noise);
  for (int i = 0; i < n; ++i) {
    const Pose2& p = truth[i];
    g.vertices2[i] = i == 0 ? p : Pose2(p.x + noise(rng), p.y + noise(rng), p.yaw + noise(rng));
  }
  auto add = [&](int i, int j) {
    io::G2oEdge2 e;
    e.from = i;
    e.to = j;
    e.measurement = Between(truth[i], truth[j]);
    e.information = TestInformation2();
    g.edges2.push_back(e);
  };
  for (int i = 0; i + 1 < n; ++i) add(i, i + 1);
  add(n - 1, 0);
  for (int i = 0; i < n / 2; i += 3) add(i, i + n / 2);
  return g;
}

TEST(KnownOptimum, Graph2BothCostsRecoverTheTruth) {
  const std::vector<Pose2> truth = CircleTruth(40);
  for (G2oCost cost : {G2oCost::kMahalanobis, G2oCost::kSeSync}) {
    for (G2oInit init : {G2oInit::kFile, G2oInit::kOdometry, G2oInit::kChordal}) {
      io::G2oGraph g = NoiseFreeGraph2(truth, 0.2, 7);
      G2oSolveOptions options;
      options.cost = cost;
      options.init = init;
      const G2oSolveResult r = SolveG2oGraph(&g, options, "circle");
      SCOPED_TRACE(std::string(G2oCostName(cost)) + " from " + G2oInitName(init));
      EXPECT_TRUE(r.summary.usable);
      EXPECT_EQ(r.fixed_ids, std::vector<int>{0});
      EXPECT_LT(r.summary.final_cost, 1e-12);
      for (int i = 0; i < 40; ++i) EXPECT_TRUE(Pose2Near(truth[i], g.vertices2[i], 1e-6, 1e-6));
    }
  }
}

TEST(KnownOptimum, ChordalIsExactOnNoiseFreeGraphs) {
  const std::vector<Pose2> truth = CircleTruth(30);
  io::G2oGraph g = NoiseFreeGraph2(truth, 1.0, 3);
  InitializeG2oGraph(&g, G2oInit::kChordal, "circle");
  for (int i = 0; i < 30; ++i) EXPECT_TRUE(Pose2Near(truth[i], g.vertices2[i], 1e-9, 1e-9));
}

TEST(KnownOptimum, Graph3BothCostsRecoverTheTruth) {
  // A helix of 30 poses with loop closures between turns.
  std::vector<Pose3> truth;
  for (int i = 0; i < 30; ++i) {
    const double t = 2 * M_PI * i / 10;
    truth.push_back(MakeTestPose3(4 * std::cos(t), 4 * std::sin(t), 0.3 * i, 0.1 * std::sin(t),
                                  0.05 * i, t + M_PI / 2));
  }
  for (G2oCost cost : {G2oCost::kMahalanobis, G2oCost::kSeSync}) {
    io::G2oGraph g;
    g.dimension = 3;
    std::mt19937 rng(5);
    std::normal_distribution<double> noise(0.0, 0.1);
    for (int i = 0; i < 30; ++i) {
      g.vertices3[i] = i == 0 ? truth[i]
                              : truth[i] * MakeTestPose3(noise(rng), noise(rng), noise(rng),
                                                         noise(rng), noise(rng), noise(rng));
    }
    auto add = [&](int i, int j) {
      io::G2oEdge3 e;
      e.from = i;
      e.to = j;
      e.measurement = truth[i].inverse() * truth[j];
      e.information = TestInformation3();
      g.edges3.push_back(e);
    };
    for (int i = 0; i + 1 < 30; ++i) add(i, i + 1);
    for (int i = 0; i + 10 < 30; i += 2) add(i, i + 10);
    G2oSolveOptions options;
    options.cost = cost;
    const G2oSolveResult r = SolveG2oGraph(&g, options, "helix");
    SCOPED_TRACE(G2oCostName(cost));
    EXPECT_TRUE(r.summary.usable);
    EXPECT_LT(r.summary.final_cost, 1e-12);
    for (int i = 0; i < 30; ++i) EXPECT_TRUE(Pose3Near(truth[i], g.vertices3[i], 1e-6, 1e-6));
  }
}

TEST(Chordal, ProjectToRotationGivesTheNearestRotation) {
  const Eigen::Matrix3d r = RotationFromRpy(0.3, -0.2, 1.0);
  const Eigen::Matrix3d projected = ProjectToRotation<3>(1.7 * r);
  EXPECT_TRUE(projected.isApprox(r, 1e-12));
  Eigen::Matrix2d reflection;
  reflection << 1, 0, 0, -1;
  EXPECT_NEAR(ProjectToRotation<2>(reflection).determinant(), 1.0, 1e-12);
}

// ------------------------------------------------- gauge and covariances

TEST(Gauge, FreeGraphGetsItsFirstPoseFixedAndSaysSo) {
  PoseGraphSmoother s;
  s.AddPose2(4, Pose2(1, 1, 0));
  s.AddPose2(9, Pose2(2, 1, 0.1));
  s.AddRelativePose2(4, 9, Pose2(1, 0, 0), Eigen::Matrix3d::Identity());
  const SmootherSummary summary = s.Solve(SmootherOptions());
  EXPECT_EQ(summary.gauge_fixed_id, 4);
  EXPECT_TRUE(Pose2Near(Pose2(1, 1, 0), s.pose2(4), 0, 0));
  EXPECT_TRUE(Pose2Near(Pose2(2, 1, 0), s.pose2(9), 1e-8, 1e-8));

  PoseGraphSmoother fixed;
  fixed.AddPose2(4, Pose2(1, 1, 0));
  fixed.AddPose2(9, Pose2(2, 1, 0.1));
  fixed.AddRelativePose2(4, 9, Pose2(1, 0, 0), Eigen::Matrix3d::Identity());
  fixed.SetConstant(9);
  EXPECT_EQ(fixed.Solve(SmootherOptions()).gauge_fixed_id, -1);
  EXPECT_TRUE(Pose2Near(Pose2(2, 1, 0.1), fixed.pose2(9), 0, 0));
}

TEST(Covariance, SingleEdgeGivesTheInverseInformation) {
  PoseGraphSmoother s;
  s.AddPose2(0, Pose2());
  s.AddPose2(1, Pose2(2, 0.5, 0));
  s.AddRelativePose2(0, 1, Pose2(2, 0.5, 0), TestInformation2());
  std::map<int, Eigen::MatrixXd> cov;
  std::string error;
  // Nothing anchors the graph yet: rank deficient.
  EXPECT_FALSE(s.ComputeCovariances({1}, &cov, &error));
  EXPECT_NE(error.find("rank deficient"), std::string::npos) << error;
  s.SetConstant(0);
  ASSERT_TRUE(s.ComputeCovariances({0, 1}, &cov, &error)) << error;
  // At b = Z with yaw~ = 0 the Jacobian de/db is the identity, so the
  // marginal covariance of b is Omega^-1.
  EXPECT_TRUE(cov[1].isApprox(TestInformation2().inverse(), 1e-9)) << cov[1];
  EXPECT_TRUE(cov[0].isZero());
}

TEST(Covariance, CameraCovarianceIsSixBySix) {
  PoseGraphSmoother s;
  s.AddPose3(0, Pose3::Identity());
  s.AddPose3(1, MakeTestPose3(1, 0, 0, 0, 0, 0));
  Matrix6d info = Matrix6d::Identity() * 100;
  s.AddPose3Prior(0, Pose3::Identity(), info);
  s.AddRelativePose3(0, 1, MakeTestPose3(1, 0, 0, 0, 0, 0), info);
  std::map<int, Eigen::MatrixXd> cov;
  std::string error;
  ASSERT_TRUE(s.ComputeCovariances({1}, &cov, &error)) << error;
  EXPECT_EQ(cov[1].rows(), 6);
  // Two chained 0.01-variance constraints: the translation variance is
  // at least the sum, 0.02, in each axis.
  for (int k = 0; k < 3; ++k) EXPECT_GE(cov[1](k, k), 0.02 - 1e-9);
}

// Ceres' quaternion tangent d turns by |2 d| (manifolds.h), so
// ComputeCovariances scales it to the rotation vector. A prior with
// information 100 on the g2o error [t; vec(q)], vec(q) = theta / 2 for a
// small rotation theta, leaves theta a variance of 4 * 0.01 per axis.
TEST(Covariance, Se3RotationIsReportedAsARotationVector) {
  PoseGraphSmoother s;
  const Pose3 p = MakeTestPose3(1, 2, 3, 0.1, 0.2, 0.3);
  s.AddPose3(0, p);
  s.AddPose3Prior(0, p, Matrix6d::Identity() * 100);
  std::map<int, Eigen::MatrixXd> cov;
  std::string error;
  ASSERT_TRUE(s.ComputeCovariances({0}, &cov, &error)) << error;
  Matrix6d expected = Matrix6d::Identity() * 0.01;
  expected.bottomRightCorner<3, 3>() *= 4.0;
  EXPECT_TRUE(cov[0].isApprox(expected, 1e-9)) << cov[0];
}

// ------------------------------------------------------------ robust loss

TEST(RobustLoss, CauchyIgnoresAWrongLoopClosure) {
  const std::vector<Pose2> truth = CircleTruth(24);
  io::G2oGraph g = NoiseFreeGraph2(truth, 0.0, 1);
  io::G2oEdge2 outlier;
  outlier.from = 0;
  outlier.to = 12;
  outlier.measurement = Pose2(0.5, 0.5, 0.0);  // the truth is ~(10, 0, pi)
  outlier.information = Eigen::Matrix3d::Identity() * 100;
  g.edges2.push_back(outlier);
  io::G2oGraph plain = g;
  // Start at the truth: a robust loss keeps a good solution good, it does
  // not find one (the chordal initialisation itself is not robust).
  G2oSolveOptions options;
  options.init = G2oInit::kFile;
  SolveG2oGraph(&plain, options, "outlier");
  options.loss.type = RobustLoss::Type::kCauchy;
  options.loss.scale = 1.0;
  SolveG2oGraph(&g, options, "outlier");
  double plain_error = 0.0;
  for (int i = 0; i < 24; ++i) {
    EXPECT_TRUE(Pose2Near(truth[i], g.vertices2[i], 0.05, 0.01)) << i;
    plain_error =
        std::max(plain_error, (truth[i].translation() - plain.vertices2[i].translation()).norm());
  }
  EXPECT_GT(plain_error, 0.5);  // without the loss the outlier bends the graph
}

// --------------------------------------------- camera and target factors

TEST(CameraFactors, CornerReprojectionRecoversCameraPose) {
  CameraIntrinsics k;
  k.width = 640;
  k.height = 480;
  k.fx = k.fy = 500;
  k.cx = 320;
  k.cy = 240;
  k.distortion = {-0.1, 0.01, 0.001, -0.001, 0.0};
  const Pose3 t_map_camera = LookAt(Eigen::Vector3d(0, -4, 2.5), Eigen::Vector3d(1, 0, 1));
  // Target board on a mast 1 m above the robot, facing -y (the camera).
  Pose3 t_robot_target = Pose3::Identity();
  t_robot_target.linear() = RotationFromRpy(M_PI / 2, 0, 0);
  t_robot_target.translation() = Eigen::Vector3d(0.1, 0, 1.0);
  std::vector<Eigen::Vector3d> corners;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) corners.emplace_back(0.1 * c - 0.1, 0.1 * r - 0.1, 0);
  }
  const std::vector<Pose2> robot_truth = {Pose2(0, 0, 0), Pose2(0.5, 0.1, 0.1),
                                          Pose2(1.0, 0.0, -0.1), Pose2(1.5, 0.2, 0.05)};

  PoseGraphSmoother s;
  constexpr int kCamera = 100, kTarget = 200;
  for (size_t i = 0; i < robot_truth.size(); ++i) {
    const Pose2& p = robot_truth[i];
    s.AddPose2(static_cast<int>(i), i == 0 ? p : Pose2(p.x + 0.05, p.y - 0.05, p.yaw + 0.02));
  }
  s.AddPose3(kCamera, t_map_camera * MakeTestPose3(0.1, -0.05, 0.1, 0.02, -0.03, 0.04));
  s.AddPose3(kTarget, t_robot_target);
  s.SetConstant(0);
  s.SetConstant(kTarget);
  const Eigen::Matrix3d odom_info = Eigen::Matrix3d::Identity() * 1e4;
  for (size_t i = 0; i + 1 < robot_truth.size(); ++i) {
    s.AddRelativePose2(static_cast<int>(i), static_cast<int>(i + 1),
                       Between(robot_truth[i], robot_truth[i + 1]), odom_info);
  }
  int observations = 0;
  for (size_t i = 0; i < robot_truth.size(); ++i) {
    for (const Eigen::Vector3d& c : corners) {
      const Eigen::Vector3d p_map = Pose3FromPose2(robot_truth[i]) * t_robot_target * c;
      Eigen::Vector2d uv;
      ASSERT_TRUE(Project(k, t_map_camera.inverse() * p_map, &uv));
      ASSERT_TRUE(k.InImage(uv));
      s.AddCornerObservation(static_cast<int>(i), kCamera, kTarget, k, c, uv, 0.5);
      ++observations;
    }
  }
  EXPECT_EQ(observations, 36);
  EXPECT_GT(s.Cost(), 1.0);
  const SmootherSummary summary = s.Solve(SmootherOptions());
  EXPECT_TRUE(summary.usable) << summary.message;
  EXPECT_LT(summary.final_cost, 1e-10);
  EXPECT_TRUE(Pose3Near(t_map_camera, s.pose3(kCamera), 1e-6, 1e-6));
  for (size_t i = 0; i < robot_truth.size(); ++i) {
    EXPECT_TRUE(Pose2Near(robot_truth[i], s.pose2(static_cast<int>(i)), 1e-6, 1e-6));
  }
  std::map<int, Eigen::MatrixXd> cov;
  std::string error;
  ASSERT_TRUE(s.ComputeCovariances({kCamera, 3}, &cov, &error)) << error;
  EXPECT_EQ(cov[kCamera].rows(), 6);
  EXPECT_GT(cov[kCamera].determinant(), 0.0);
}

TEST(CameraFactors, Pose2PriorPullsTowardsThePrior) {
  PoseGraphSmoother s;
  s.AddPose2(0, Pose2(1, 1, 1));
  s.AddPose2Prior(0, Pose2(2, -1, 0.5), Eigen::Matrix3d::Identity());
  s.Solve(SmootherOptions());
  EXPECT_TRUE(Pose2Near(Pose2(2, -1, 0.5), s.pose2(0), 1e-8, 1e-8));
}

// ------------------------------------------------------------ bad input

TEST(BadInput, BuilderNamesTheUnknownOrMisusedId) {
  PoseGraphSmoother s;
  s.AddPose2(0, Pose2());
  s.AddPose3(1, Pose3::Identity());
  EXPECT_TRUE(ThrowsInputError([&] { s.AddPose2(0, Pose2()); }, {"pose id 0", "twice"}));
  EXPECT_TRUE(
      ThrowsInputError([&] { s.AddRelativePose2(0, 7, Pose2(), Eigen::Matrix3d::Identity()); },
                       {"unknown pose id 7"}));
  EXPECT_TRUE(ThrowsInputError(
      [&] { s.AddRelativePose2(0, 1, Pose2(), Eigen::Matrix3d::Identity()); }, {"SE(3)"}));
  EXPECT_TRUE(ThrowsInputError([&] { s.AddPose2(5, Pose2(NAN, 0, 0)); }, {"not finite"}));
  SmootherOptions bad;
  bad.num_threads = 0;
  EXPECT_TRUE(ThrowsInputError([&] { s.Solve(bad); }, {"num_threads"}));
}

TEST(BadInput, G2oFilesGiveFileAndLine) {
  const std::string non_pd = WriteScratchFile(
      "non_pd.g2o", "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nEDGE_SE2 0 1 1 0 0 1 0 0 -1 0 1\n");
  EXPECT_TRUE(
      ThrowsInputError([&] { io::ReadG2o(non_pd); }, {"non_pd.g2o:3:", "not positive definite"}));
  const std::string duplicate =
      WriteScratchFile("dup.g2o", "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 0 1 0 0\n");
  EXPECT_TRUE(ThrowsInputError([&] { io::ReadG2o(duplicate); }, {"dup.g2o:2:", "duplicate"}));
  const std::string dangling =
      WriteScratchFile("dangling.g2o",
                       "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nEDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n"
                       "EDGE_SE2 1 5 1 0 0 1 0 0 1 0 1\n");
  io::G2oReadOptions strict;
  strict.allow_missing_vertices = false;
  EXPECT_TRUE(
      ThrowsInputError([&] { io::ReadG2o(dangling, strict); }, {"dangling.g2o:4:", "vertex 5"}));
  // The default repair creates vertex 5 and reports it; odometry places it.
  io::G2oReadReport report;
  io::G2oGraph g = io::ReadG2o(dangling, {}, &report);
  EXPECT_EQ(report.created_vertices, 1);
  G2oSolveOptions options;
  options.init = G2oInit::kOdometry;
  SolveG2oGraph(&g, options, dangling);
  EXPECT_TRUE(Pose2Near(Pose2(2, 0, 0), g.vertices2[5], 1e-8, 1e-8));
  // Unknown records are skipped and counted, not silently dropped.
  const std::string unknown =
      WriteScratchFile("unknown.g2o",
                       "VERTEX_SE2 0 0 0 0\nVERTEX_XY 7 1 2\nVERTEX_SE2 1 1 0 0\n"
                       "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n");
  io::ReadG2o(unknown, {}, &report);
  EXPECT_EQ(report.skipped_types["VERTEX_XY"], 1);
}

TEST(BadInput, DisconnectedGraphIsAnInputError) {
  const std::string path = WriteScratchFile(
      "two_parts.g2o", "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\nEDGE_SE2 2 3 1 0 0 1 0 0 1 0 1\n");
  io::G2oGraph g = io::ReadG2o(path);
  for (G2oInit init : {G2oInit::kFile, G2oInit::kOdometry, G2oInit::kChordal}) {
    G2oSolveOptions options;
    options.init = init;
    EXPECT_TRUE(ThrowsInputError([&] { SolveG2oGraph(&g, options, path); },
                                 {"two_parts.g2o", "not connected", "vertex 2"}));
  }
}

TEST(Names, InitAndCostRoundTrip) {
  for (G2oInit i : {G2oInit::kFile, G2oInit::kOdometry, G2oInit::kChordal}) {
    G2oInit parsed;
    ASSERT_TRUE(ParseG2oInit(G2oInitName(i), &parsed));
    EXPECT_EQ(parsed, i);
  }
  G2oCost cost;
  EXPECT_TRUE(ParseG2oCost("sesync", &cost));
  EXPECT_EQ(cost, G2oCost::kSeSync);
  EXPECT_FALSE(ParseG2oCost("chi2", &cost));
}

}  // namespace
}  // namespace sightline::smoother
