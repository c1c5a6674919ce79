#include "estimation/smoother/pose_graph.h"

#include <ceres/covariance.h>
#include <ceres/loss_function.h>
#include <ceres/solver.h>

#include <chrono>
#include <cmath>

#include "estimation/geometry/error.h"
#include "estimation/smoother/manifolds.h"

namespace sightline::smoother {

namespace {

ceres::LossFunction* MakeLoss(const RobustLoss& loss) {
  switch (loss.type) {
    case RobustLoss::Type::kHuber:
      return new ceres::HuberLoss(loss.scale);
    case RobustLoss::Type::kCauchy:
      return new ceres::CauchyLoss(loss.scale);
    case RobustLoss::Type::kNone:
      break;
  }
  return nullptr;
}

}  // namespace

bool SmootherOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& why) {
    if (error != nullptr) *error = why;
    return false;
  };
  if (max_iterations < 0) return fail("max_iterations must be >= 0");
  if (num_threads < 1) return fail("num_threads must be >= 1");
  if (!(function_tolerance >= 0) || !(gradient_tolerance >= 0) || !(parameter_tolerance >= 0)) {
    return fail("tolerances must be >= 0");
  }
  return true;
}

PoseGraphSmoother::PoseGraphSmoother() {
  ceres::Problem::Options options;
  // One manifold object serves every block of its kind.
  options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_ = std::make_unique<ceres::Problem>(options);
}

PoseGraphSmoother::~PoseGraphSmoother() = default;

namespace {
Se2Manifold* SharedSe2Manifold() {
  static Se2Manifold m;
  return &m;
}
Se3Manifold* SharedSe3Manifold() {
  static Se3Manifold m;
  return &m;
}
}  // namespace

PoseGraphSmoother::Block& PoseGraphSmoother::AddBlock(int id, bool is_se3) {
  const auto [it, inserted] = blocks_.emplace(id, Block());
  if (!inserted) throw InputError("pose id " + std::to_string(id) + " added twice");
  it->second.is_se3 = is_se3;
  return it->second;
}

void PoseGraphSmoother::AddPose2(int id, const Pose2& initial) {
  if (!initial.IsFinite()) throw InputError("pose " + std::to_string(id) + " is not finite");
  Block& b = AddBlock(id, false);
  b.x[0] = initial.x;
  b.x[1] = initial.y;
  b.x[2] = initial.yaw;
  problem_->AddParameterBlock(b.x.data(), kPose2Size, SharedSe2Manifold());
}

void PoseGraphSmoother::AddPose3(int id, const Pose3& initial) {
  if (!IsFinite(initial)) throw InputError("pose " + std::to_string(id) + " is not finite");
  Block& b = AddBlock(id, true);
  const Eigen::Quaterniond q(initial.rotation());
  Eigen::Map<Eigen::Vector3d>(b.x.data()) = initial.translation();
  Eigen::Map<Eigen::Vector4d>(b.x.data() + 3) = q.normalized().coeffs();
  problem_->AddParameterBlock(b.x.data(), kPose3Size, SharedSe3Manifold());
}

double* PoseGraphSmoother::Se2Block(int id, const char* what) {
  const auto it = blocks_.find(id);
  if (it == blocks_.end()) {
    throw InputError(std::string(what) + ": unknown pose id " + std::to_string(id));
  }
  if (it->second.is_se3) {
    throw InputError(std::string(what) + ": pose " + std::to_string(id) +
                     " is SE(3), an SE(2) pose is expected");
  }
  return it->second.x.data();
}

double* PoseGraphSmoother::Se3Block(int id, const char* what) {
  const auto it = blocks_.find(id);
  if (it == blocks_.end()) {
    throw InputError(std::string(what) + ": unknown pose id " + std::to_string(id));
  }
  if (!it->second.is_se3) {
    throw InputError(std::string(what) + ": pose " + std::to_string(id) +
                     " is SE(2), an SE(3) pose is expected");
  }
  return it->second.x.data();
}

void PoseGraphSmoother::SetConstant(int id) {
  const auto it = blocks_.find(id);
  if (it == blocks_.end()) throw InputError("SetConstant: unknown pose id " + std::to_string(id));
  problem_->SetParameterBlockConstant(it->second.x.data());
}

void PoseGraphSmoother::AddRelativePose2(int from, int to, const Pose2& measurement,
                                         const Eigen::Matrix3d& information,
                                         const RobustLoss& loss) {
  double* a = Se2Block(from, "relative SE(2) edge");
  double* b = Se2Block(to, "relative SE(2) edge");
  problem_->AddResidualBlock(new RelativePose2Factor(measurement, information), MakeLoss(loss), a,
                             b);
}

void PoseGraphSmoother::AddSeSyncRelativePose2(int from, int to, const Pose2& measurement,
                                               const SeSyncWeights& weights,
                                               const RobustLoss& loss) {
  double* a = Se2Block(from, "SE-Sync SE(2) edge");
  double* b = Se2Block(to, "SE-Sync SE(2) edge");
  problem_->AddResidualBlock(new SeSyncPose2Factor(measurement, weights), MakeLoss(loss), a, b);
}

void PoseGraphSmoother::AddRelativePose3(int from, int to, const Pose3& measurement,
                                         const Eigen::Matrix<double, 6, 6>& information,
                                         const RobustLoss& loss) {
  double* a = Se3Block(from, "relative SE(3) edge");
  double* b = Se3Block(to, "relative SE(3) edge");
  problem_->AddResidualBlock(new ceres::AutoDiffCostFunction<RelativePose3Error, 6, 7, 7>(
                                 new RelativePose3Error(measurement, information)),
                             MakeLoss(loss), a, b);
}

void PoseGraphSmoother::AddSeSyncRelativePose3(int from, int to, const Pose3& measurement,
                                               const SeSyncWeights& weights,
                                               const RobustLoss& loss) {
  double* a = Se3Block(from, "SE-Sync SE(3) edge");
  double* b = Se3Block(to, "SE-Sync SE(3) edge");
  problem_->AddResidualBlock(new ceres::AutoDiffCostFunction<SeSyncPose3Error, 6, 7, 7>(
                                 new SeSyncPose3Error(measurement, weights)),
                             MakeLoss(loss), a, b);
}

void PoseGraphSmoother::AddPose2Prior(int id, const Pose2& prior,
                                      const Eigen::Matrix3d& information, const RobustLoss& loss) {
  double* x = Se2Block(id, "SE(2) prior");
  problem_->AddResidualBlock(new ceres::AutoDiffCostFunction<Pose2PriorError, 3, 3>(
                                 new Pose2PriorError(prior, information)),
                             MakeLoss(loss), x);
  has_prior_ = true;
}

void PoseGraphSmoother::AddPose3Prior(int id, const Pose3& prior,
                                      const Eigen::Matrix<double, 6, 6>& information,
                                      const RobustLoss& loss) {
  double* x = Se3Block(id, "SE(3) prior");
  problem_->AddResidualBlock(new ceres::AutoDiffCostFunction<Pose3PriorError, 6, 7>(
                                 new Pose3PriorError(prior, information)),
                             MakeLoss(loss), x);
  has_prior_ = true;
}

void PoseGraphSmoother::AddCornerObservation(int robot_pose_id, int camera_id, int target_id,
                                             const CameraIntrinsics& intrinsics,
                                             const Eigen::Vector3d& p_target,
                                             const Eigen::Vector2d& uv, double sigma_px,
                                             const RobustLoss& loss) {
  if (!(sigma_px > 0) || !std::isfinite(sigma_px)) {
    throw InputError("corner observation: sigma_px must be positive and finite");
  }
  if (!intrinsics.IsValid()) throw InputError("corner observation: invalid camera intrinsics");
  double* robot = Se2Block(robot_pose_id, "corner observation (robot pose)");
  double* camera = Se3Block(camera_id, "corner observation (camera)");
  double* target = Se3Block(target_id, "corner observation (target mount)");
  problem_->AddResidualBlock(new ceres::AutoDiffCostFunction<CornerReprojectionError, 2, 3, 7, 7>(
                                 new CornerReprojectionError(intrinsics, p_target, uv, sigma_px)),
                             MakeLoss(loss), robot, camera, target);
}

SmootherSummary PoseGraphSmoother::Solve(const SmootherOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("smoother options: " + why);
  SmootherSummary out;

  // The gauge: a pose graph's cost is invariant under moving every pose by
  // the same rigid transform, so one pose must be held (or a prior given).
  bool anchored = has_prior_;
  for (const auto& [id, block] : blocks_) {
    if (problem_->IsParameterBlockConstant(block.x.data())) anchored = true;
  }
  if (!anchored && options.fix_gauge_if_free && !blocks_.empty()) {
    int chosen = -1;
    for (const auto& [id, block] : blocks_) {
      if (!block.is_se3) {
        chosen = id;
        break;
      }
    }
    if (chosen < 0) chosen = blocks_.begin()->first;
    SetConstant(chosen);
    out.gauge_fixed_id = chosen;
  }

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  so.trust_region_strategy_type = options.trust_region == SmootherOptions::TrustRegion::kDogleg
                                      ? ceres::DOGLEG
                                      : ceres::LEVENBERG_MARQUARDT;
  so.max_num_iterations = options.max_iterations;
  so.num_threads = options.num_threads;
  so.function_tolerance = options.function_tolerance;
  so.gradient_tolerance = options.gradient_tolerance;
  so.parameter_tolerance = options.parameter_tolerance;
  so.minimizer_progress_to_stdout = options.verbose;
  so.logging_type = options.verbose ? ceres::PER_MINIMIZER_ITERATION : ceres::SILENT;
  so.use_nonmonotonic_steps = options.use_nonmonotonic_steps;

  ceres::Solver::Summary summary;
  const auto start = std::chrono::steady_clock::now();
  ceres::Solve(so, problem_.get(), &summary);
  out.solve_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  // Ceres reports 1/2 sum ||r||^2.
  out.initial_cost = 2.0 * summary.initial_cost;
  out.final_cost = 2.0 * summary.final_cost;
  // Ceres records the initial evaluation as iteration 0.
  out.iterations = summary.iterations.empty() ? 0 : static_cast<int>(summary.iterations.size()) - 1;
  out.termination = ceres::TerminationTypeToString(summary.termination_type);
  out.message = summary.message;
  out.full_report = summary.FullReport();
  out.usable = summary.IsSolutionUsable();
  out.num_residual_blocks = summary.num_residual_blocks;
  out.num_parameters = summary.num_effective_parameters_reduced;
  return out;
}

double PoseGraphSmoother::Cost() const {
  double cost = 0.0;
  problem_->Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, nullptr);
  return 2.0 * cost;
}

Pose2 PoseGraphSmoother::pose2(int id) const {
  const double* x = const_cast<PoseGraphSmoother*>(this)->Se2Block(id, "pose2");
  return Pose2(x[0], x[1], x[2]);
}

Pose3 PoseGraphSmoother::pose3(int id) const {
  const double* x = const_cast<PoseGraphSmoother*>(this)->Se3Block(id, "pose3");
  Eigen::Quaterniond q(x[6], x[3], x[4], x[5]);
  return MakePose3(Eigen::Vector3d(x[0], x[1], x[2]), q.normalized());
}

std::vector<int> PoseGraphSmoother::ids() const {
  std::vector<int> out;
  out.reserve(blocks_.size());
  for (const auto& [id, block] : blocks_) out.push_back(id);
  return out;
}

bool PoseGraphSmoother::ComputeCovariances(const std::vector<int>& ids,
                                           std::map<int, Eigen::MatrixXd>* covariances,
                                           std::string* error) {
  ceres::Covariance::Options co;
  co.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  co.algorithm_type = ceres::SPARSE_QR;
  ceres::Covariance covariance(co);
  std::vector<std::pair<const double*, const double*>> pairs;
  for (int id : ids) {
    const auto it = blocks_.find(id);
    if (it == blocks_.end()) {
      if (error != nullptr) *error = "unknown pose id " + std::to_string(id);
      return false;
    }
    pairs.emplace_back(it->second.x.data(), it->second.x.data());
  }
  if (!covariance.Compute(pairs, problem_.get())) {
    if (error != nullptr) {
      *error =
          "ceres::Covariance failed: the Jacobian is rank deficient (is the gauge fixed and is "
          "every pose constrained?)";
    }
    return false;
  }
  covariances->clear();
  for (int id : ids) {
    const Block& b = blocks_.at(id);
    const int n = b.is_se3 ? 6 : 3;
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> c(n, n);
    covariance.GetCovarianceBlockInTangentSpace(b.x.data(), b.x.data(), c.data());
    Eigen::MatrixXd out = c;
    if (b.is_se3) {
      // EigenQuaternionManifold's tangent d turns by |2 d| (manifolds.h):
      // the rotation vector is 2 d.
      out.bottomRows<3>() *= 2.0;
      out.rightCols<3>() *= 2.0;
    }
    (*covariances)[id] = out;
  }
  return true;
}

}  // namespace sightline::smoother
