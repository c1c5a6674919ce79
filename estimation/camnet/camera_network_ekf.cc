#include "estimation/camnet/camera_network_ekf.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

#include "estimation/camnet/chi_square.h"
#include "estimation/camnet/lie.h"
#include "estimation/geometry/error.h"
#include "estimation/rbpf/motion_model.h"

namespace sightline::camnet {

namespace {

constexpr int kRobotDim = 3;
constexpr int kCameraDim = 6;

// Objects closer than this to a camera are its own wall, not an occluder
// (the simulator's kCameraWallClearanceM, frontends/sim/simulator.cc).
constexpr double kCameraWallClearanceM = 0.3;

// Square root of the largest eigenvalue of a 3x3 covariance block.
double LargestStddev(const Eigen::Matrix3d& c) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(c, Eigen::EigenvaluesOnly);
  return std::sqrt(std::max(0.0, eig.eigenvalues().maxCoeff()));
}

// In place: the predicted paths symmetrize a 60-dimensional covariance at
// every step.
void Symmetrize(Eigen::MatrixXd* p) {
  Eigen::MatrixXd& m = *p;
  for (Eigen::Index j = 0; j < m.cols(); ++j) {
    for (Eigen::Index i = j + 1; i < m.rows(); ++i) {
      const double v = 0.5 * (m(i, j) + m(j, i));
      m(i, j) = v;
      m(j, i) = v;
    }
  }
}

// Invariant errors (camera_network_ekf.h): conversions to the conventional
// perturbations to first order, retractions and exact errors.
// Robot: (dx, dy, dyaw) = M xi, since R(phi) p + rho ~ p + phi (-y, x) + rho.
Eigen::Matrix3d RobotInvariantToAdditive(const Pose2& r) {
  Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
  m(0, 2) = -r.y;
  m(1, 2) = r.x;
  return m;
}
Eigen::Matrix3d RobotAdditiveToInvariant(const Pose2& r) {
  Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
  m(0, 2) = r.y;
  m(1, 2) = -r.x;
  return m;
}
// Camera: (dp, dtheta_right) = C xi: Exp(theta) t + rho ~ t + rho - [t]x theta
// and Exp(theta) R = R Exp(R^T theta).
Matrix6d CameraInvariantToRight(const Pose3& c) {
  Matrix6d m = Matrix6d::Zero();
  m.topLeftCorner<3, 3>().setIdentity();
  m.topRightCorner<3, 3>() = -Skew(c.translation());
  m.bottomRightCorner<3, 3>() = c.linear().transpose();
  return m;
}
Matrix6d CameraRightToInvariant(const Pose3& c) {
  Matrix6d m = Matrix6d::Zero();
  m.topLeftCorner<3, 3>().setIdentity();
  m.topRightCorner<3, 3>() = Skew(c.translation()) * c.linear();
  m.bottomRightCorner<3, 3>() = c.linear();
  return m;
}
// The robot's error seen as a camera's: the planar rigid motion in R^6.
Eigen::Matrix<double, 6, 3> RobotToCameraEmbedding() {
  Eigen::Matrix<double, 6, 3> e = Eigen::Matrix<double, 6, 3>::Zero();
  e(0, 0) = 1.0;
  e(1, 1) = 1.0;
  e(5, 2) = 1.0;
  return e;
}
Pose2 RetractRobot(const Pose2& r, const Eigen::Vector3d& xi) {
  const double c = std::cos(xi(2)), s = std::sin(xi(2));
  return Pose2(c * r.x - s * r.y + xi(0), s * r.x + c * r.y + xi(1), r.yaw + xi(2));
}
Pose3 RetractCamera(const Pose3& pose, const Vector6d& xi) {
  const Eigen::Matrix3d rotation = ExpSO3(xi.tail<3>());
  Pose3 out = Pose3::Identity();
  out.linear() = Orthonormalize(rotation * pose.linear());
  out.translation() = rotation * pose.translation() + xi.head<3>();
  return out;
}
// xi with truth = Retract(estimate, xi).
Eigen::Vector3d RobotInvariantError(const Pose2& estimate, const Pose2& truth) {
  const double phi = NormalizeAngle(truth.yaw - estimate.yaw);
  const double c = std::cos(phi), s = std::sin(phi);
  return Eigen::Vector3d(truth.x - (c * estimate.x - s * estimate.y),
                         truth.y - (s * estimate.x + c * estimate.y), phi);
}
Vector6d CameraInvariantError(const Pose3& estimate, const Pose3& truth) {
  Vector6d xi;
  xi.tail<3>() = LogSO3(truth.linear() * estimate.linear().transpose());
  xi.head<3>() = truth.translation() - ExpSO3(xi.tail<3>()) * estimate.translation();
  return xi;
}
// Poses relative to the centre of the rigid motions (see Recentre).
Pose2 Rel(const Pose2& r, const Eigen::Vector2d& c) {
  return Pose2(r.x - c.x(), r.y - c.y(), r.yaw);
}
Pose2 Abs(const Pose2& r, const Eigen::Vector2d& c) {
  return Pose2(r.x + c.x(), r.y + c.y(), r.yaw);
}
Pose3 Rel(const Pose3& p, const Eigen::Vector2d& c) {
  Pose3 out = p;
  out.translation().head<2>() -= c;
  return out;
}
Pose3 Abs(const Pose3& p, const Eigen::Vector2d& c) {
  Pose3 out = p;
  out.translation().head<2>() += c;
  return out;
}
// PredictCorners with the Jacobians over the invariant errors.
bool InvariantCorners(const Pose2& robot, const Pose3& camera, const Eigen::Vector2d& centre,
                      const CameraIntrinsics& k, const std::vector<Eigen::Vector3d>& points_robot,
                      Eigen::VectorXd* h, Eigen::MatrixXd* h_robot, Eigen::MatrixXd* h_camera) {
  if (!PredictCorners(robot, camera, k, points_robot, h, h_robot, h_camera)) return false;
  *h_robot = (*h_robot * RobotInvariantToAdditive(Rel(robot, centre))).eval();
  *h_camera = (*h_camera * CameraInvariantToRight(Rel(camera, centre))).eval();
  return true;
}

}  // namespace

const char* OutcomeName(DetectionOutcome outcome) {
  switch (outcome) {
    case DetectionOutcome::kUpdated:
      return "updated";
    case DetectionOutcome::kInitialized:
      return "initialized";
    case DetectionOutcome::kGated:
      return "gated";
    case DetectionOutcome::kUnknownCamera:
      return "unknown_camera";
    case DetectionOutcome::kUnknownTag:
      return "unknown_tag";
    case DetectionOutcome::kCornerOutsideImage:
      return "corner_outside_image";
    case DetectionOutcome::kDegenerateCorners:
      return "degenerate_corners";
    case DetectionOutcome::kInitializationFailed:
      return "initialization_failed";
    case DetectionOutcome::kInitializationDeferred:
      return "initialization_deferred";
  }
  return "?";
}

bool CameraNetworkEkfOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& s) {
    if (why != nullptr) *why = s;
    return false;
  };
  auto positive = [](double v) { return v > 0.0 && std::isfinite(v); };
  if (!positive(pixel_noise_stddev_px)) return fail("pixel_noise_stddev_px must be > 0");
  if (!odometry_noise.IsValid()) return fail("odometry alphas must be >= 0 and finite");
  if (!positive(initial_robot_stddev_m) || !positive(initial_robot_stddev_rad)) {
    return fail("the initial robot standard deviations must be > 0");
  }
  if (!(gate_probability > 0.0 && gate_probability <= 1.0)) {
    return fail("gate_probability must be in (0, 1]");
  }
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (!(corner_outside_tolerance_px >= 0.0))
    return fail("corner_outside_tolerance_px must be >= 0");
  if (!(min_corner_spread_px >= 0.0)) return fail("min_corner_spread_px must be >= 0");
  if (!positive(predicted_step_m) || !positive(predicted_step_rad) ||
      !positive(predicted_detection_spacing_m) || !positive(predicted_update_spacing_m)) {
    return fail("the predicted step and detection spacing must be > 0");
  }
  if (!(predicted_fix_spacing_m >= 0.0) || !positive(predicted_fix_stddev_m) ||
      !positive(predicted_fix_stddev_rad)) {
    return fail("predicted_fix_spacing_m must be >= 0 and the predicted fix's deviations > 0");
  }
  if (!(max_view_angle_rad > 0.0 && max_view_angle_rad <= M_PI)) {
    return fail("max_view_angle_rad must be in (0, pi]");
  }
  if (!(predicted_range_margin_m >= 0.0) || !(predicted_view_angle_margin_rad >= 0.0) ||
      !(predicted_image_margin_px >= 0.0) || !(predicted_tag_size_factor >= 1.0)) {
    return fail("the predicted-visibility margins must be >= 0 and the tag size factor >= 1");
  }
  return true;
}

Uncertainty GaussianUncertainty(const Eigen::MatrixXd& covariance) {
  Uncertainty u;
  u.dim = static_cast<int>(covariance.rows());
  if (u.dim == 0) return u;
  u.trace = covariance.trace();
  const Eigen::LLT<Eigen::MatrixXd> llt(covariance);
  if (llt.info() == Eigen::Success) {
    u.log_det = 2.0 * llt.matrixLLT().diagonal().array().log().sum();
  } else {
    // Rank deficient at rounding level: the log of the clamped eigenvalues.
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(covariance, Eigen::EigenvaluesOnly);
    u.log_det = eig.eigenvalues().cwiseMax(1e-300).array().log().sum();
  }
  u.entropy_nats = 0.5 * (u.dim * std::log(2.0 * M_PI * M_E) + u.log_det);
  return u;
}

CameraNetworkEkf::CameraNetworkEkf(const CameraNetworkEkfOptions& options,
                                   const TargetModel& target,
                                   const std::vector<NetworkCamera>& cameras,
                                   const Pose2& initial_pose_map_robot)
    : robot_(initial_pose_map_robot), centre_(initial_pose_map_robot.translation()) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("camera-network EKF options: " + why);
  if (target.tags.empty()) throw InputError("camera-network EKF: the target has no tags");
  if (!initial_pose_map_robot.IsFinite()) throw InputError("camera-network EKF: bad start pose");
  auto config = std::make_shared<Config>();
  config->options = options;
  config->target = target;
  config->cameras = cameras;
  for (size_t i = 0; i < cameras.size(); ++i) {
    const NetworkCamera& c = cameras[i];
    if (!c.intrinsics.IsValid()) {
      throw InputError("camera-network EKF: camera '" + c.id + "' has invalid intrinsics");
    }
    if (!config->camera_index.emplace(c.id, static_cast<int>(i)).second) {
      throw InputError("camera-network EKF: camera '" + c.id + "' is listed twice");
    }
  }
  for (const TargetTag& tag : target.tags) {
    if (!(tag.size_m > 0.0)) throw InputError("camera-network EKF: tag size must be > 0");
    config->corners_in_robot[tag.id] = target.TagCornersInRobot(tag);
  }
  config->gate_threshold.push_back(0.0);
  for (size_t n = 1; n <= target.tags.size(); ++n) {
    config->gate_threshold.push_back(
        options.gate_probability >= 1.0
            ? std::numeric_limits<double>::infinity()
            : ChiSquareQuantile(options.gate_probability, 8.0 * static_cast<double>(n)));
  }
  config_ = std::move(config);
  slot_of_.assign(cameras.size(), -1);
  pending_.resize(cameras.size());
  Eigen::Matrix3d prior = Eigen::Matrix3d::Zero();
  prior.diagonal() << std::pow(options.initial_robot_stddev_m, 2),
      std::pow(options.initial_robot_stddev_m, 2), std::pow(options.initial_robot_stddev_rad, 2);
  const Eigen::Matrix3d a = RobotAdditiveToInvariant(initial_pose_map_robot);
  covariance_ = a * prior * a.transpose();
}

void CameraNetworkEkf::SetOcclusionMap(std::shared_ptr<const OccupancyMap> map) {
  auto config = std::make_shared<Config>(*config_);
  config->occlusion_map = std::move(map);
  config_ = std::move(config);
}

// ---------------------------------------------------------------- prediction

void CameraNetworkEkf::Predict(const Pose2& odom_from, const Pose2& odom_to) {
  // Q over the additive error of the predicted pose (exact 'from'): the
  // linearized Table 5.5 model, J diag(var(rot1), var(trans), var(rot2)) J^T,
  // J = d pose / d (rot1, trans, rot2), as motion_model.h's
  // PredictionCovariance but without its floors (1 mm, 0.05 deg per
  // increment, there for the particle filter's densities): summed over the
  // thousands of increments of a run they would swamp a centimetre-accurate
  // trajectory given as the motion input, and the simulator draws no such
  // noise.
  const auto& alphas = config_->options.odometry_noise.alphas;
  const rbpf::OdometryIncrement u = rbpf::Decompose(odom_from, odom_to);
  const double r1 = u.rot1 * u.rot1, t2 = u.trans * u.trans, r2 = u.rot2 * u.rot2;
  const double min_variance = config_->options.min_increment_variance;
  const Eigen::Vector3d variances(std::max(min_variance, alphas[0] * r1 + alphas[1] * t2),
                                  std::max(min_variance, alphas[2] * t2 + alphas[3] * (r1 + r2)),
                                  std::max(min_variance, alphas[0] * r2 + alphas[1] * t2));
  const double heading = robot_.yaw + u.rot1;
  Eigen::Matrix3d j;
  j << -u.trans * std::sin(heading), std::cos(heading), 0.0,  //
      u.trans * std::cos(heading), std::sin(heading), 0.0,    //
      1.0, 0.0, 1.0;
  const Eigen::Matrix3d q = j * variances.asDiagonal() * j.transpose();
  robot_ = robot_ * Between(odom_from, odom_to);
  // truth_k = G(xi) est_k and truth_k+1 = truth_k * u = G(xi) est_k+1 up to
  // the increment's noise: F = I; the noise maps into invariant coordinates
  // at the new pose.
  const Eigen::Matrix3d a = RobotAdditiveToInvariant(Rel(robot_, centre_));
  covariance_.topLeftCorner<kRobotDim, kRobotDim>() += a * q * a.transpose();
  Recentre(robot_.translation());
}

// The rigid motions G(xi) turn about a centre c: p -> R (p - c) + c + rho.
// Far from c a small turn moves points by metres and the first-order algebra
// of the errors degrades, so c follows the robot; moving it by d changes the
// coordinates linearly, rho' = rho + (R - I) d ~ rho + theta x d.
void CameraNetworkEkf::Recentre(const Eigen::Vector2d& centre) {
  const Eigen::Vector2d d = centre - centre_;
  centre_ = centre;
  if (d.squaredNorm() == 0.0) return;
  // P <- T P T^T with T = I except, per robot pose (x, y, yaw),
  // T(x, yaw) = -d.y and T(y, yaw) = d.x, and per camera (rho, theta) the
  // block T(rho, theta) = -[d]x, d = (d.x, d.y, 0). T only adds multiples of
  // the heading and rotation rows (which it leaves alone) to the position
  // rows, so T P and then (T P) T^T are done in place, row by row and column
  // by column: O(n^2) where the dense product was O(n^3), which counted
  // because the predicted paths recentre at every step.
  const auto transform = [&](auto line) {
    const auto robot = [&](int o) {
      line(o) += -d.y() * line(o + 2);
      line(o + 1) += d.x() * line(o + 2);
    };
    robot(0);
    for (const auto& views : pending_) {
      for (const PendingView& v : views) robot(v.clone_offset);
    }
    for (const MappedCamera& c : mapped_) {
      const int o = c.offset;
      line(o) += -d.y() * line(o + 5);
      line(o + 1) += d.x() * line(o + 5);
      line(o + 2) += d.y() * line(o + 3) - d.x() * line(o + 4);
    }
  };
  transform([&](int i) { return covariance_.row(i); });
  transform([&](int j) { return covariance_.col(j); });
  Symmetrize(&covariance_);
}

// ------------------------------------------------------------------- update

void CameraNetworkEkf::JosephUpdate(const Eigen::MatrixXd& h_full, const Eigen::MatrixXd& gain,
                                    double variance) {
  // P+ = (I - K H) P (I - K H)^T + K R K^T, R = variance I.
  Eigen::MatrixXd a = -gain * h_full;
  a.diagonal().array() += 1.0;
  covariance_ = a * covariance_ * a.transpose() + variance * gain * gain.transpose();
  Symmetrize(&covariance_);
}

void CameraNetworkEkf::RetractOtherStates(const Eigen::VectorXd& delta, const MappedCamera* skip) {
  for (std::vector<PendingView>& views : pending_) {
    for (PendingView& v : views) {
      v.pose_map_robot = Abs(
          RetractRobot(Rel(v.pose_map_robot, centre_), delta.segment<kRobotDim>(v.clone_offset)),
          centre_);
    }
  }
  for (MappedCamera& c : mapped_) {
    if (&c == skip) continue;
    c.pose_map_camera =
        Abs(RetractCamera(Rel(c.pose_map_camera, centre_), delta.segment<kCameraDim>(c.offset)),
            centre_);
  }
}

void CameraNetworkEkf::UpdateRobotPose(const Pose2& z, const Eigen::Matrix3d& r_additive) {
  if (!z.IsFinite()) throw InputError("robot pose fix: non-finite pose");
  const Eigen::LLT<Eigen::Matrix3d> r_llt(r_additive);
  if (!r_additive.allFinite() || !r_additive.isApprox(r_additive.transpose(), 1e-9) ||
      r_llt.info() != Eigen::Success) {
    throw InputError("robot pose fix: the covariance is not symmetric positive definite");
  }
  // In invariant coordinates the fix measures the robot's error directly,
  // z_inv = xi_robot + n_inv with n_inv = A n (A: additive -> invariant at
  // the estimate): H = [I 0 ...].
  const Pose2 rel = Rel(robot_, centre_);
  const Eigen::Vector3d innovation = RobotInvariantError(rel, Rel(z, centre_));
  const Eigen::Matrix3d a = RobotAdditiveToInvariant(rel);
  const Eigen::Matrix3d r = a * r_additive * a.transpose();
  const Eigen::MatrixXd pht = covariance_.leftCols<kRobotDim>();
  const Eigen::Matrix3d s = covariance_.topLeftCorner<kRobotDim, kRobotDim>() + r;
  const Eigen::LLT<Eigen::Matrix3d> llt(s);
  const Eigen::MatrixXd gain = llt.solve(pht.transpose()).transpose();  // n x 3
  const Eigen::VectorXd delta = gain * innovation;
  robot_ = Abs(RetractRobot(rel, delta.head<kRobotDim>()), centre_);
  RetractOtherStates(delta, nullptr);
  // With H = [I 0] and the optimal gain, P+ = P - K S K^T = P - K (P H^T)^T:
  // O(n^2) instead of the Joseph form's O(n^3), which matters because
  // predicted paths apply a fix every half metre (predicted_fix_spacing_m).
  covariance_.noalias() -= gain * pht.transpose();
  Symmetrize(&covariance_);
  Recentre(robot_.translation());
}

UpdateReport CameraNetworkEkf::Update(const std::string& camera_id,
                                      const std::vector<TagObservation>& tags) {
  const Config& config = *config_;
  const CameraNetworkEkfOptions& options = config.options;
  UpdateReport report;
  const auto it = config.camera_index.find(camera_id);
  if (it == config.camera_index.end()) {
    report.outcome = DetectionOutcome::kUnknownCamera;
    report.message = "camera '" + camera_id + "' is not in the network";
    return report;
  }
  const int network_index = it->second;
  const NetworkCamera& camera = config.cameras[static_cast<size_t>(network_index)];
  const CameraIntrinsics& k = camera.intrinsics;

  // Checks every detection must pass, whatever the source.
  Measurement m;
  std::vector<int> tag_ids;
  std::vector<TagObservation> used_tags;
  for (size_t t = 0; t < tags.size(); ++t) {
    const TagObservation& tag = tags[t];
    const auto corners = config.corners_in_robot.find(tag.tag_id);
    if (corners == config.corners_in_robot.end()) {
      report.rejected_tags.push_back(
          {t, DetectionOutcome::kUnknownTag,
           "tag " + std::to_string(tag.tag_id) + " is not a tag of the target"});
      continue;
    }
    if (std::find(tag_ids.begin(), tag_ids.end(), tag.tag_id) != tag_ids.end()) {
      report.rejected_tags.push_back(
          {t, DetectionOutcome::kUnknownTag,
           "tag " + std::to_string(tag.tag_id) + " is seen twice by the camera at one time"});
      continue;
    }
    bool inside = true;
    std::string where;
    for (size_t c = 0; c < 4 && inside; ++c) {
      const Eigen::Vector2d& uv = tag.corners_px[c];
      if (!uv.allFinite() || !k.InImage(uv, -options.corner_outside_tolerance_px)) {
        inside = false;
        where = "corner " + std::to_string(c) + " (" + std::to_string(uv.x()) + ", " +
                std::to_string(uv.y()) + ") is outside the " + std::to_string(k.width) + "x" +
                std::to_string(k.height) + " image";
      }
    }
    if (!inside) {
      report.rejected_tags.push_back({t, DetectionOutcome::kCornerOutsideImage, where});
      continue;
    }
    std::string why;
    if (CornersDegenerate(tag.corners_px, options.min_corner_spread_px, &why)) {
      report.rejected_tags.push_back({t, DetectionOutcome::kDegenerateCorners,
                                      "tag " + std::to_string(tag.tag_id) + ": " + why});
      continue;
    }
    tag_ids.push_back(tag.tag_id);
    used_tags.push_back(tag);
    for (size_t c = 0; c < 4; ++c) {
      m.points_robot.push_back(corners->second[c]);
      m.pixels.push_back(tag.corners_px[c]);
    }
  }
  if (used_tags.empty()) {
    report.outcome = report.rejected_tags.empty() ? DetectionOutcome::kUnknownTag
                                                  : report.rejected_tags.front().reason;
    report.message = tags.empty() ? "no tags" : report.rejected_tags.front().message;
    return report;
  }
  if (slot_of_[static_cast<size_t>(network_index)] < 0) {
    UpdateReport init = Initialize(network_index, m, tag_ids, used_tags);
    if (init.outcome == DetectionOutcome::kInitialized) {
      DropPendingViews(network_index);
    } else if (init.outcome == DetectionOutcome::kInitializationDeferred) {
      init = AddPendingView(network_index, m, init);
    }
    init.rejected_tags = std::move(report.rejected_tags);
    return init;
  }

  MappedCamera& mapped = mapped_[static_cast<size_t>(slot_of_[static_cast<size_t>(network_index)])];
  const int n = state_dim();
  const int dim = static_cast<int>(2 * m.pixels.size());
  const double variance = options.pixel_noise_stddev_px * options.pixel_noise_stddev_px;
  Eigen::VectorXd z(dim);
  for (size_t i = 0; i < m.pixels.size(); ++i) z.segment<2>(2 * static_cast<int>(i)) = m.pixels[i];

  // Iterated EKF (Bell & Cathey 1993): with x_i = x0 (+) delta_i,
  //   delta_{i+1} = K_i (z - h(x_i) + H_i delta_i),  K_i = P H_i^T (H_i P H_i^T + R)^-1.
  const Pose2 robot0 = robot_;
  const Pose3 camera0 = mapped.pose_map_camera;
  Eigen::VectorXd delta = Eigen::VectorXd::Zero(n);
  Eigen::MatrixXd h_full, gain;
  Pose2 robot_i = robot0;
  Pose3 camera_i = camera0;
  int iterations = 0;
  for (; iterations < options.max_iterations; ++iterations) {
    Eigen::VectorXd h;
    Eigen::MatrixXd h_robot, h_camera;
    const bool ok =
        InvariantCorners(robot_i, camera_i, centre_, k, m.points_robot, &h, &h_robot, &h_camera);
    if (!ok) {
      if (iterations == 0) {
        report.outcome = DetectionOutcome::kGated;
        report.message = "the target is behind the estimated camera";
        ++num_gated_;
        ++mapped.gated;
        return report;
      }
      break;  // keep the last good iterate
    }
    h_full = Eigen::MatrixXd::Zero(dim, n);
    h_full.leftCols<kRobotDim>() = h_robot;
    h_full.middleCols(mapped.offset, kCameraDim) = h_camera;
    // Only the robot and camera columns of H are non-zero.
    const Eigen::MatrixXd pht =
        covariance_.leftCols<kRobotDim>() * h_robot.transpose() +
        covariance_.middleCols(mapped.offset, kCameraDim) * h_camera.transpose();
    Eigen::MatrixXd s =
        h_robot * pht.topRows<kRobotDim>() + h_camera * pht.middleRows(mapped.offset, kCameraDim);
    s.diagonal().array() += variance;
    const Eigen::LLT<Eigen::MatrixXd> llt(s);
    gain = llt.solve(pht.transpose()).transpose();
    Eigen::VectorXd innovation = z - h;
    if (iterations == 0) {
      report.innovation_mahalanobis_sq = innovation.dot(llt.solve(innovation));
      report.innovation_dof = dim;
      if (report.innovation_mahalanobis_sq > config.gate_threshold[used_tags.size()]) {
        report.outcome = DetectionOutcome::kGated;
        report.message = "innovation " + std::to_string(report.innovation_mahalanobis_sq) +
                         " outside the chi-square(" + std::to_string(dim) + ") gate " +
                         std::to_string(config.gate_threshold[used_tags.size()]);
        ++num_gated_;
        ++mapped.gated;
        return report;
      }
    }
    innovation +=
        h_robot * delta.head<kRobotDim>() + h_camera * delta.segment(mapped.offset, kCameraDim);
    const Eigen::VectorXd next = gain * innovation;
    const double change = (next - delta).norm();
    delta = next;
    robot_i = Abs(RetractRobot(Rel(robot0, centre_), delta.head<kRobotDim>()), centre_);
    camera_i = Abs(RetractCamera(Rel(camera0, centre_), delta.segment<kCameraDim>(mapped.offset)),
                   centre_);
    if (change < options.iteration_tolerance) {
      ++iterations;
      break;
    }
  }
  // The posterior: every state moves by its part of delta; the covariance
  // takes the Jacobian and gain of the last linearization.
  robot_ = robot_i;
  RetractOtherStates(delta, &mapped);
  mapped.pose_map_camera = camera_i;
  JosephUpdate(h_full, gain, variance);
  ++mapped.detections;
  ++num_updates_;
  report.outcome = DetectionOutcome::kUpdated;
  report.tags_used = static_cast<int>(used_tags.size());
  report.iterations = iterations;
  return report;
}

UpdateReport CameraNetworkEkf::Initialize(int network_index, const Measurement& m,
                                          const std::vector<int>& tag_ids,
                                          const std::vector<TagObservation>& tags) {
  const Config& config = *config_;
  const NetworkCamera& camera = config.cameras[static_cast<size_t>(network_index)];
  UpdateReport report;
  if (static_cast<int>(tags.size()) < config.options.min_tags_for_initialization) {
    report.outcome = DetectionOutcome::kInitializationDeferred;
    report.message = "camera '" + camera.id + "': waiting for a view of " +
                     std::to_string(config.options.min_tags_for_initialization) + " tags";
    return report;
  }
  // Guesses of T_robot_camera from each tag's homography.
  std::vector<Pose3> guesses;
  for (size_t t = 0; t < tags.size(); ++t) {
    const TargetTag* tag = config.target.FindTag(tag_ids[t]);
    for (const Pose3& camera_tag :
         TagPoseGuesses(camera.intrinsics, tags[t].corners_px, tag->size_m)) {
      guesses.push_back(tag->pose_robot_tag * camera_tag.inverse());
    }
  }
  const PoseSolution pnp = SolveCameraPose(
      camera.intrinsics, m.points_robot, m.pixels, config.options.pixel_noise_stddev_px, guesses,
      config.options.pose_solver,
      [](const Pose3& robot_camera) { return robot_camera.translation().z() > 0.0; });
  if (!pnp.converged) {
    report.outcome = DetectionOutcome::kInitializationFailed;
    report.message = "camera '" + camera.id + "': " + pnp.message;
    return report;
  }
  if (pnp.ambiguity_ratio < config.options.min_ambiguity_ratio) {
    report.outcome = DetectionOutcome::kInitializationDeferred;
    report.message = "camera '" + camera.id + "': ambiguous first view (cost ratio " +
                     std::to_string(pnp.ambiguity_ratio) + ")";
    return report;
  }
  const double position_sd = LargestStddev(pnp.covariance.topLeftCorner<3, 3>());
  const double rotation_sd = LargestStddev(pnp.covariance.bottomRightCorner<3, 3>());
  if (position_sd > config.options.max_initial_position_stddev_m ||
      rotation_sd > config.options.max_initial_rotation_stddev_rad) {
    report.outcome = DetectionOutcome::kInitializationDeferred;
    report.message = "camera '" + camera.id + "': first view too weak (PnP sigma " +
                     std::to_string(position_sd) + " m, " + std::to_string(rotation_sd) + " rad)";
    return report;
  }
  // T_map_camera = T_map_robot * T_robot_camera. In invariant errors the
  // robot's error is the camera's (the same rigid motion of the map), and
  // the PnP error (right perturbation in the robot frame) maps through
  // (dp, dtheta) = (R_map_robot dp_robot, dtheta).
  const Pose3 map_robot = Pose3FromPose2(robot_);
  const Pose3 map_camera = map_robot * pnp.pose_frame_camera;
  const Eigen::Matrix<double, 6, 3> g_robot = RobotToCameraEmbedding();
  Matrix6d g_measurement = Matrix6d::Identity();
  g_measurement.topLeftCorner<3, 3>() = map_robot.linear();
  g_measurement = (CameraRightToInvariant(Rel(map_camera, centre_)) * g_measurement).eval();

  const Eigen::MatrixXd cross = g_robot * covariance_.topRows<kRobotDim>();  // 6 x n
  AppendCamera(network_index, map_camera,
               g_robot * covariance_.topLeftCorner<kRobotDim, kRobotDim>() * g_robot.transpose() +
                   g_measurement * pnp.covariance * g_measurement.transpose(),
               cross, 1);
  report.outcome = DetectionOutcome::kInitialized;
  report.tags_used = static_cast<int>(tags.size());
  report.iterations = pnp.iterations;
  report.message =
      "camera '" + camera.id + "' added (PnP rms " + std::to_string(pnp.rms_px) + " px)";
  return report;
}

void CameraNetworkEkf::AppendCamera(int network_index, const Pose3& pose_map_camera,
                                    const Matrix6d& covariance, const Eigen::MatrixXd& cross,
                                    int detections) {
  const int n = state_dim();
  Eigen::MatrixXd grown = Eigen::MatrixXd::Zero(n + kCameraDim, n + kCameraDim);
  grown.topLeftCorner(n, n) = covariance_;
  grown.block(n, 0, kCameraDim, n) = cross;
  grown.block(0, n, n, kCameraDim) = cross.transpose();
  grown.block<kCameraDim, kCameraDim>(n, n) = covariance;
  covariance_ = std::move(grown);
  Symmetrize(&covariance_);
  MappedCamera mapped;
  mapped.network_index = network_index;
  mapped.offset = n;
  mapped.pose_map_camera = pose_map_camera;
  mapped.detections = detections;
  slot_of_[static_cast<size_t>(network_index)] = static_cast<int>(mapped_.size());
  mapped_.push_back(mapped);
}

void CameraNetworkEkf::RemoveStateBlock(int offset, int size) {
  std::vector<int> keep;
  for (int i = 0; i < state_dim(); ++i) {
    if (i < offset || i >= offset + size) keep.push_back(i);
  }
  covariance_ = covariance_(keep, keep).eval();
  for (MappedCamera& c : mapped_) {
    if (c.offset > offset) c.offset -= size;
  }
  for (std::vector<PendingView>& views : pending_) {
    for (PendingView& v : views) {
      if (v.clone_offset > offset) v.clone_offset -= size;
    }
  }
}

void CameraNetworkEkf::DropPendingViews(int network_index) {
  std::vector<PendingView>& views = pending_[static_cast<size_t>(network_index)];
  while (!views.empty()) {
    const int offset = views.back().clone_offset;
    views.pop_back();
    RemoveStateBlock(offset, kRobotDim);
  }
}

UpdateReport CameraNetworkEkf::AddPendingView(int network_index, const Measurement& m,
                                              UpdateReport deferred) {
  const CameraNetworkEkfOptions& options = config_->options;
  std::vector<PendingView>& views = pending_[static_cast<size_t>(network_index)];
  if (!views.empty()) {
    const Pose2 moved = Between(views.back().pose_map_robot, robot_);
    if (moved.translation().norm() < options.view_spacing_m &&
        std::abs(moved.yaw) < options.view_spacing_rad) {
      return deferred;  // too close to the last view to add information cheaply
    }
  }
  if (static_cast<int>(views.size()) >= options.max_initialization_views) {
    const int offset = views.front().clone_offset;
    views.erase(views.begin());
    RemoveStateBlock(offset, kRobotDim);
  }
  // Clone the robot pose: x_clone = x_robot, fully correlated.
  const int n = state_dim();
  Eigen::MatrixXd grown(n + kRobotDim, n + kRobotDim);
  grown.topLeftCorner(n, n) = covariance_;
  grown.block(n, 0, kRobotDim, n) = covariance_.topRows<kRobotDim>();
  grown.block(0, n, n, kRobotDim) = covariance_.leftCols<kRobotDim>();
  grown.block<kRobotDim, kRobotDim>(n, n) = covariance_.topLeftCorner<kRobotDim, kRobotDim>();
  covariance_ = std::move(grown);
  views.push_back({n, robot_, m});
  if (static_cast<int>(views.size()) < options.min_initialization_views) return deferred;
  UpdateReport init = InitializeFromViews(network_index);
  if (init.outcome != DetectionOutcome::kInitialized) return deferred;
  return init;
}

UpdateReport CameraNetworkEkf::InitializeFromViews(int network_index) {
  const Config& config = *config_;
  const NetworkCamera& camera = config.cameras[static_cast<size_t>(network_index)];
  const std::vector<PendingView>& views = pending_[static_cast<size_t>(network_index)];
  UpdateReport report;
  report.outcome = DetectionOutcome::kInitializationDeferred;
  // All corners in the map frame through the clones' means; guesses from
  // every view's tags.
  std::vector<Eigen::Vector3d> points_map;
  std::vector<Eigen::Vector2d> pixels;
  std::vector<Pose3> guesses;
  for (const PendingView& v : views) {
    const Pose3 map_robot = Pose3FromPose2(v.pose_map_robot);
    for (size_t i = 0; i < v.m.points_robot.size(); ++i) {
      points_map.push_back(map_robot * v.m.points_robot[i]);
      pixels.push_back(v.m.pixels[i]);
    }
    for (size_t t = 0; t + 3 < v.m.pixels.size(); t += 4) {
      // Which tag: the one whose corners these are.
      for (const TargetTag& tag : config.target.tags) {
        if (config.corners_in_robot.at(tag.id)[0] != v.m.points_robot[t]) continue;
        const std::array<Eigen::Vector2d, 4> corners = {v.m.pixels[t], v.m.pixels[t + 1],
                                                        v.m.pixels[t + 2], v.m.pixels[t + 3]};
        for (const Pose3& camera_tag : TagPoseGuesses(camera.intrinsics, corners, tag.size_m)) {
          guesses.push_back(map_robot * tag.pose_robot_tag * camera_tag.inverse());
        }
      }
    }
  }
  const PoseSolution pnp =
      SolveCameraPose(camera.intrinsics, points_map, pixels, config.options.pixel_noise_stddev_px,
                      guesses, config.options.pose_solver,
                      [](const Pose3& map_camera) { return map_camera.translation().z() > 0.0; });
  if (!pnp.converged || pnp.ambiguity_ratio < config.options.min_ambiguity_ratio) return report;
  if (LargestStddev(pnp.covariance.topLeftCorner<3, 3>()) >
          config.options.max_initial_position_stddev_m ||
      LargestStddev(pnp.covariance.bottomRightCorner<3, 3>()) >
          config.options.max_initial_rotation_stddev_rad) {
    return report;
  }
  // dc = sum_k A_k dr_k + noise, A_k = -M^-1 H_ck^T H_rk, M^-1 = cov / sigma^2.
  const double variance =
      config.options.pixel_noise_stddev_px * config.options.pixel_noise_stddev_px;
  // In conventional coordinates (PredictCorners' Jacobians, the solver's
  // covariance), then into invariant ones.
  const Matrix6d m_inverse = pnp.covariance / variance;
  const Matrix6d to_invariant = CameraRightToInvariant(Rel(pnp.pose_frame_camera, centre_));
  std::vector<Eigen::Matrix<double, 6, 3>> a;
  for (const PendingView& v : views) {
    Eigen::VectorXd h;
    Eigen::MatrixXd h_robot, h_camera;
    if (!PredictCorners(v.pose_map_robot, pnp.pose_frame_camera, camera.intrinsics,
                        v.m.points_robot, &h, &h_robot, &h_camera)) {
      return report;
    }
    a.push_back(to_invariant * (-m_inverse * h_camera.transpose() * h_robot) *
                RobotInvariantToAdditive(Rel(v.pose_map_robot, centre_)));
  }
  const int n = state_dim();
  Eigen::MatrixXd cross = Eigen::MatrixXd::Zero(kCameraDim, n);
  for (size_t k = 0; k < views.size(); ++k) {
    cross += a[k] * covariance_.middleRows<kRobotDim>(views[k].clone_offset);
  }
  Matrix6d p_cc = to_invariant * pnp.covariance * to_invariant.transpose();
  for (size_t k = 0; k < views.size(); ++k) {
    p_cc += cross.middleCols<kRobotDim>(views[k].clone_offset) * a[k].transpose();
  }
  const int num_views = static_cast<int>(views.size());
  AppendCamera(network_index, pnp.pose_frame_camera, p_cc, cross, num_views);
  DropPendingViews(network_index);
  report.outcome = DetectionOutcome::kInitialized;
  report.tags_used = 1;
  report.iterations = pnp.iterations;
  report.message = "camera '" + camera.id + "' added from " + std::to_string(views.size()) +
                   " views (PnP rms " + std::to_string(pnp.rms_px) + " px)";
  return report;
}

std::vector<int> CameraNetworkEkf::FilterIndices(bool with_robot) const {
  std::vector<int> idx;
  if (with_robot) {
    for (int i = 0; i < kRobotDim; ++i) idx.push_back(i);
  }
  for (const MappedCamera& c : mapped_) {
    for (int i = 0; i < kCameraDim; ++i) idx.push_back(c.offset + i);
  }
  return idx;
}

// ---------------------------------------------------------------- accessors

const CameraNetworkEkf::MappedCamera* CameraNetworkEkf::FindMapped(
    const std::string& camera_id) const {
  const auto it = config_->camera_index.find(camera_id);
  if (it == config_->camera_index.end()) return nullptr;
  const int slot = slot_of_[static_cast<size_t>(it->second)];
  return slot < 0 ? nullptr : &mapped_[static_cast<size_t>(slot)];
}

bool CameraNetworkEkf::IsMapped(const std::string& camera_id) const {
  return FindMapped(camera_id) != nullptr;
}

std::vector<std::string> CameraNetworkEkf::MappedCameraIds() const {
  std::vector<std::string> ids;
  for (const MappedCamera& c : mapped_) {
    ids.push_back(config_->cameras[static_cast<size_t>(c.network_index)].id);
  }
  return ids;
}

Pose3 CameraNetworkEkf::camera_pose(const std::string& camera_id) const {
  const MappedCamera* c = FindMapped(camera_id);
  assert(c != nullptr);
  return c->pose_map_camera;
}

Matrix6d CameraNetworkEkf::camera_covariance(const std::string& camera_id) const {
  const MappedCamera* c = FindMapped(camera_id);
  assert(c != nullptr);
  const Matrix6d m = CameraInvariantToRight(Rel(c->pose_map_camera, centre_));
  return m * covariance_.block<kCameraDim, kCameraDim>(c->offset, c->offset) * m.transpose();
}

Eigen::Matrix3d CameraNetworkEkf::robot_covariance() const {
  const Eigen::Matrix3d m = RobotInvariantToAdditive(Rel(robot_, centre_));
  return m * covariance_.topLeftCorner<kRobotDim, kRobotDim>() * m.transpose();
}

int CameraNetworkEkf::num_detections(const std::string& camera_id) const {
  const MappedCamera* c = FindMapped(camera_id);
  return c == nullptr ? 0 : c->detections;
}

Uncertainty CameraNetworkEkf::RobotUncertainty() const {
  return GaussianUncertainty(covariance_.topLeftCorner<kRobotDim, kRobotDim>());
}

Uncertainty CameraNetworkEkf::CameraMapUncertainty() const {
  const std::vector<int> idx = FilterIndices(false);
  return GaussianUncertainty(covariance_(idx, idx));
}

double CameraNetworkEkf::RobotNees(const Pose2& truth_map_robot) const {
  const Eigen::Vector3d e =
      RobotInvariantError(Rel(robot_, centre_), Rel(truth_map_robot, centre_));
  return e.dot(covariance_.topLeftCorner<kRobotDim, kRobotDim>().ldlt().solve(e));
}

double CameraNetworkEkf::RobotNeesAdditive(const Pose2& truth_map_robot) const {
  const Eigen::Vector3d e(truth_map_robot.x - robot_.x, truth_map_robot.y - robot_.y,
                          NormalizeAngle(truth_map_robot.yaw - robot_.yaw));
  return e.dot(robot_covariance().ldlt().solve(e));
}

double CameraNetworkEkf::CameraNees(const std::string& camera_id,
                                    const Pose3& truth_map_camera) const {
  const MappedCamera* c = FindMapped(camera_id);
  assert(c != nullptr);
  const Vector6d e =
      CameraInvariantError(Rel(c->pose_map_camera, centre_), Rel(truth_map_camera, centre_));
  return e.dot(covariance_.block<kCameraDim, kCameraDim>(c->offset, c->offset).ldlt().solve(e));
}

double CameraNetworkEkf::CameraNeesRight(const std::string& camera_id,
                                         const Pose3& truth_map_camera) const {
  const Vector6d e = CameraPoseError(camera_pose(camera_id), truth_map_camera);
  return e.dot(camera_covariance(camera_id).ldlt().solve(e));
}

double CameraNetworkEkf::CameraMapNees(const std::map<std::string, Pose3>& truth, int* dof) const {
  std::vector<int> offsets;
  std::vector<Vector6d> errors;
  for (const MappedCamera& c : mapped_) {
    const auto it = truth.find(config_->cameras[static_cast<size_t>(c.network_index)].id);
    if (it == truth.end()) continue;
    offsets.push_back(c.offset);
    errors.push_back(
        CameraInvariantError(Rel(c.pose_map_camera, centre_), Rel(it->second, centre_)));
  }
  const int m = static_cast<int>(offsets.size()) * kCameraDim;
  if (dof != nullptr) *dof = m;
  if (m == 0) return 0.0;
  Eigen::MatrixXd p(m, m);
  Eigen::VectorXd e(m);
  for (size_t i = 0; i < offsets.size(); ++i) {
    e.segment<kCameraDim>(kCameraDim * static_cast<int>(i)) = errors[i];
    for (size_t j = 0; j < offsets.size(); ++j) {
      p.block<kCameraDim, kCameraDim>(kCameraDim * static_cast<int>(i),
                                      kCameraDim * static_cast<int>(j)) =
          covariance_.block<kCameraDim, kCameraDim>(offsets[i], offsets[j]);
    }
  }
  return e.dot(p.ldlt().solve(e));
}

// ------------------------------------------------------------------- belief

// Over robot and cameras: the pose clones of waiting cameras are bookkeeping.
double CameraNetworkEkf::Entropy() const {
  const bool joint =
      config_->options.belief_entropy == CameraNetworkEkfOptions::BeliefEntropy::kJoint;
  const std::vector<int> idx = FilterIndices(joint);
  if (idx.empty()) return 0.0;
  return GaussianUncertainty(covariance_(idx, idx)).entropy_nats;
}

std::unique_ptr<Belief> CameraNetworkEkf::Clone() const {
  // Config (intrinsics, target, options, occlusion map) is shared; the state
  // is a few dozen numbers and one small dense covariance.
  return std::make_unique<CameraNetworkEkf>(*this);
}

CameraNetworkEkf::Measurement CameraNetworkEkf::PredictedMeasurement(const MappedCamera& mapped,
                                                                     const Pose2& robot) const {
  const Config& config = *config_;
  const NetworkCamera& camera = config.cameras[static_cast<size_t>(mapped.network_index)];
  const Pose3 map_robot = Pose3FromPose2(robot);
  const Pose3 camera_map = mapped.pose_map_camera.inverse();
  const Eigen::Vector3d camera_position = mapped.pose_map_camera.translation();
  Measurement m;
  for (const TargetTag& tag : config.target.tags) {
    const Pose3 map_tag = map_robot * tag.pose_robot_tag;
    const Eigen::Vector3d to_camera = camera_position - map_tag.translation();
    const double distance = to_camera.norm();
    const CameraNetworkEkfOptions& o = config.options;
    if (!(distance <= camera.max_detection_range_m - o.predicted_range_margin_m) ||
        distance < 1e-9) {
      continue;
    }
    const Eigen::Vector3d face_normal = -map_tag.linear().col(2);
    const double view_angle =
        std::max(0.0, o.max_view_angle_rad - o.predicted_view_angle_margin_rad);
    if (!(face_normal.dot(to_camera) > distance * std::cos(view_angle))) continue;
    const auto& corners = config.corners_in_robot.at(tag.id);
    std::array<Eigen::Vector2d, 4> uv;
    bool visible = true;
    for (size_t c = 0; c < 4 && visible; ++c) {
      visible = Project(camera.intrinsics, camera_map * (map_robot * corners[c]), &uv[c]) &&
                camera.intrinsics.InImage(uv[c], o.predicted_image_margin_px);
    }
    for (size_t c = 0; c < 4 && visible; ++c) {
      visible = (uv[c] - uv[(c + 1) % 4]).norm() >= o.min_tag_size_px * o.predicted_tag_size_factor;
    }
    if (visible && config.occlusion_map != nullptr) {
      const Eigen::Vector2d from = camera_position.head<2>();
      const Eigen::Vector2d to = map_tag.translation().head<2>();
      const Eigen::Vector2d d = to - from;
      visible =
          d.norm() <= kCameraWallClearanceM ||
          config.occlusion_map->LineOfSight(from + kCameraWallClearanceM * d.normalized(), to);
    }
    if (!visible) continue;
    for (size_t c = 0; c < 4; ++c) {
      m.points_robot.push_back(corners[c]);
      m.pixels.push_back(uv[c]);
    }
  }
  return m;
}

void CameraNetworkEkf::IntegratePredictedObservations(const PlannedPath& path, Rng& /*rng*/) {
  if (path.poses_map_robot.empty()) return;
  const CameraNetworkEkfOptions& options = config_->options;
  const double spacing =
      std::max(options.predicted_update_spacing_m, options.predicted_detection_spacing_m);
  const double variance = options.pixel_noise_stddev_px * options.pixel_noise_stddev_px *
                          options.predicted_detection_spacing_m / spacing;
  robot_ = path.poses_map_robot.front();
  double since_detection_m = 0.0, since_fix_m = 0.0;
  const Eigen::Matrix3d fix_covariance =
      Eigen::Vector3d(options.predicted_fix_stddev_m * options.predicted_fix_stddev_m,
                      options.predicted_fix_stddev_m * options.predicted_fix_stddev_m,
                      options.predicted_fix_stddev_rad * options.predicted_fix_stddev_rad)
          .asDiagonal();
  for (size_t i = 1; i < path.poses_map_robot.size(); ++i) {
    const Pose2& a = path.poses_map_robot[i - 1];
    const Pose2& b = path.poses_map_robot[i];
    const Pose2 motion = Between(a, b);
    const double length = motion.translation().norm();
    const int steps = std::max(
        1,
        static_cast<int>(std::ceil(std::max(length / options.predicted_step_m,
                                            std::abs(motion.yaw) / options.predicted_step_rad))));
    // Poses along the segment: interpolated position and heading.
    Pose2 previous = a;
    for (int step = 1; step <= steps; ++step) {
      const double f = static_cast<double>(step) / steps;
      const Pose2 next(a.x + f * (b.x - a.x), a.y + f * (b.y - a.y),
                       a.yaw + f * NormalizeAngle(b.yaw - a.yaw));
      Predict(previous, next);  // odometry equal to the plan: the mean follows the path
      robot_ = next;
      const double moved = (next.translation() - previous.translation()).norm();
      since_detection_m += moved;
      since_fix_m += moved;
      previous = next;
      if (options.predicted_fix_spacing_m > 0.0 && since_fix_m >= options.predicted_fix_spacing_m) {
        since_fix_m = 0.0;
        UpdateRobotPose(robot_, fix_covariance);  // zero innovation: the covariance only
      }
      if (since_detection_m < spacing) continue;
      since_detection_m = 0.0;
      for (const MappedCamera& mapped : mapped_) {
        const Measurement m = PredictedMeasurement(mapped, robot_);
        if (m.points_robot.empty()) continue;
        const NetworkCamera& camera = config_->cameras[static_cast<size_t>(mapped.network_index)];
        Eigen::VectorXd h;
        Eigen::MatrixXd h_robot, h_camera;
        if (!InvariantCorners(robot_, mapped.pose_map_camera, centre_, camera.intrinsics,
                              m.points_robot, &h, &h_robot, &h_camera)) {
          continue;
        }
        const int dim = static_cast<int>(h.size());
        // Expected information: a detection is fused with the probability
        // that the real filter accepts this camera's detections (its gate
        // record, Laplace's rule), i.e. with the variance divided by it.
        const double accepted =
            options.predicted_acceptance_from_gate_record
                ? (mapped.detections + 1.0) / (mapped.detections + mapped.gated + 2.0)
                : 1.0;
        const double fused_variance = variance / accepted;
        Eigen::MatrixXd h_full = Eigen::MatrixXd::Zero(dim, state_dim());
        h_full.leftCols<kRobotDim>() = h_robot;
        h_full.middleCols(mapped.offset, kCameraDim) = h_camera;
        const Eigen::MatrixXd pht = covariance_ * h_full.transpose();
        Eigen::MatrixXd s = h_full * pht;
        s.diagonal().array() += fused_variance;
        const Eigen::MatrixXd gain = s.llt().solve(pht.transpose()).transpose();
        JosephUpdate(h_full, gain, fused_variance);
      }
    }
  }
}

}  // namespace sightline::camnet
