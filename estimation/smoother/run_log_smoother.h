// The batch counterpart of the camera-network EKF (estimation/camnet): one
// Ceres problem over the whole run log, solved by PoseGraphSmoother.
//
// Unknowns:
//   * robot keyframes, SE(2) pose_map_robot at ODOM messages: the one each
//     detection group is attached to, plus one every 'keyframe_spacing_m' /
//     'keyframe_spacing_rad' of odometry in between, the first and the last;
//   * every camera's T_map_camera, SE(3).
// Factors:
//   * odometry between consecutive keyframes: the composed odometry motion
//     with the first-order covariance of its ODOM increments under the
//     Probabilistic Robotics Table 5.6 model (ComposeOdometry below; the
//     EKF's Predict applies the same model increment by increment);
//   * each tag corner of each detection: CornerReprojectionError (factors.h)
//     with the pixel noise and a robust loss (Huber by default);
//   * optionally a second motion chain from another trajectory of the run
//     (e.g. the RBPF's trajectory.tum), interpolated to the keyframes' stamps,
//     with its own Table 5.6 noise (TrajectoryConstraints).
// Gauge: keyframe 0 is held constant at the first ODOM pose, which defines
// the map frame exactly as the EKF's start pose does
// (camnet::InitialPoseOfRunLog). The target is rigid on the robot at the
// run log's TargetModel (its mount block is held constant).
//
// Data association as in camnet::FilterRunLog: the consecutive SL_DETECTION
// lines of one camera at one time form one detection group, taken at the
// robot pose of the last ODOM message before it in file order (the first ODOM
// for detections before any), so both estimators see the same measurements.
// Detections are checked as the EKF checks them (unknown tag, a tag twice in
// one group, corners outside the image, degenerate corners); the ones that
// fail are skipped and reported.
//
// Initial values: keyframes from the odometry; cameras from the given
// estimate (the EKF's), unless that estimate, at the odometry keyframes, puts
// most of the camera's detections behind the camera or reprojects them worse
// than 'max_initial_rms_px'. That happens: the EKF's robot track is corrected
// away from the raw odometry by every camera it passes, so on the hospital
// demo drive's wheel odometry 8 of the 10 EKF cameras reproject at 100-900
// px rms at the odometry poses. Those cameras, and cameras without a given
// estimate, start from a PnP solve (camnet/pose_solver.h) over a window of
// consecutive detection groups at their odometry keyframes (locally
// consistent). Ceres cannot start where a residual cannot be evaluated (a
// corner behind the camera), so such detections wait for a first solve and
// are added for a second one if the solution can evaluate them (skipped as
// "behind_camera" otherwise). Solved with SuiteSparse sparse Cholesky
// (SmootherOptions; the default here is non-monotonic Levenberg-Marquardt,
// see the .cc), then ceres::Covariance for the marginals of every camera and
// of keyframes every 'pose_covariance_spacing_m'.
#ifndef SIGHTLINE_ESTIMATION_SMOOTHER_RUN_LOG_SMOOTHER_H_
#define SIGHTLINE_ESTIMATION_SMOOTHER_RUN_LOG_SMOOTHER_H_

#include <Eigen/Core>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "estimation/geometry/camera_model.h"
#include "estimation/geometry/pose2.h"
#include "estimation/geometry/pose3.h"
#include "estimation/smoother/pose_graph.h"
#include "frontends/sensors/robot_model.h"
#include "frontends/sensors/run_log.h"

namespace sightline::smoother {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

// The relative motion between two poses of a dead-reckoned chain and its
// covariance.
struct RelativeMotion {
  Pose2 measurement;  // poses[first]^-1 poses[last]
  // Over the g2o error of RelativePose2Factor, e = [R_z^T dt; dyaw]
  // (dt the additive error of the relative translation in the frame of
  // poses[first]): its inverse is the factor's information.
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
};

// Composes the increments poses[first] -> poses[first + 1] -> ... ->
// poses[last] of an odometry chain. Each increment (rot1, trans, rot2) has
// the Table 5.6 variances alpha1 rot^2 + alpha2 trans^2 (rotations) and
// alpha3 trans^2 + alpha4 (rot1^2 + rot2^2) (translation), each floored at
// 'min_increment_variance' as the EKF does; the relative pose X in the frame
// of poses[first] propagates to first order,
//   S <- F S F^T + J diag(var) J^T,  F = d(X (+) u)/dX,  J = d(X (+) u)/du
// (camnet::CameraNetworkEkf::Predict's Q, summed along the chain).
// Requires first <= last < poses.size().
RelativeMotion ComposeOdometry(const std::vector<Pose2>& poses, size_t first, size_t last,
                               const OdometryNoise& noise, double min_increment_variance);

// A second motion input: a trajectory of the same run (time, pose_map_robot,
// increasing time), e.g. the RBPF's best trajectory.
struct TrajectoryConstraints {
  std::vector<std::pair<double, Pose2>> poses;
  // Table 5.6 per ODOM increment of the trajectory interpolated to the ODOM
  // stamps (the same model `calibrate --trajectory-alphas` gives the EKF).
  OdometryNoise noise;
  RobustLoss loss;
};

struct RunLogSmootherOptions {
  // Measurement and motion noise: give the EKF's (CameraNetworkEkfOptions).
  double pixel_noise_stddev_px = 0.5;
  OdometryNoise odometry_noise;
  double min_increment_variance = 1e-12;
  // Added to the diagonal of each composed motion covariance (m^2, m^2,
  // rad^2): a keyframe pair the robot only turned between has, under Table
  // 5.6, no lateral variance at all. Keep it tiny: it accumulates over the
  // thousand-odd keyframes of a run like a random walk (1e-8 rad^2 per
  // keyframe would be 0.2 deg of heading, 20 cm at 50 m, after 1500).
  double min_motion_variance = 1e-12;

  // Robust loss on the motion factors (none: wheel odometry is what Table
  // 5.6 describes). A SLAM trajectory given as the motion input jumps where
  // its scan matcher corrects itself (the RBPF's: up to 0.2 m / 2 deg within
  // a 0.2 s step on the hospital drive), which no random-walk model covers.
  RobustLoss motion_loss;

  // Keyframes between detections (at every detection group regardless).
  double keyframe_spacing_m = 0.5;
  double keyframe_spacing_rad = 0.25;

  // Robust loss on each corner's 2-vector residual, which is whitened by the
  // pixel noise: Huber at 3 leaves 99 % of Gaussian corners (chi^2(2) < 9.2)
  // in its quadratic part.
  RobustLoss corner_loss{RobustLoss::Type::kHuber, 3.0};

  // Detection checks, as CameraNetworkEkfOptions.
  double corner_outside_tolerance_px = 3.0;
  double min_corner_spread_px = 1.0;

  // Initialization of cameras (see the top of this file).
  double max_initial_rms_px = 25.0;
  // Detection groups per PnP window (consecutive in time).
  int max_initialization_views = 20;

  // Marginal covariances: every camera, and keyframes at least this far
  // apart along the odometry path (and the last one); <= 0: no keyframes.
  bool compute_covariances = true;
  double pose_covariance_spacing_m = 1.0;

  SmootherOptions solver;

  RunLogSmootherOptions();
  bool IsValid(std::string* why) const;
};

// A camera of the network: its intrinsics (known) and an initial estimate
// of its pose (e.g. the EKF's), if any.
struct SmootherCamera {
  std::string id;
  CameraIntrinsics intrinsics;
  std::optional<Pose3> initial_pose_map_camera;
};

struct SmoothedCamera {
  std::string id;
  // In the problem: it has usable detections and an initial pose.
  bool estimated = false;
  // "given", "pnp", or "pnp (the given estimate ...)"; why not estimated.
  std::string initialization;
  Pose3 pose_map_camera = Pose3::Identity();
  // Over the right perturbation of camnet/corner_model.h (t = t^ + dp,
  // R = R^ Exp(dtheta)), the convention of the EKF's camera_covariance and
  // of cameras.yaml.
  std::optional<Matrix6d> covariance;
  int detections = 0;  // tag detections in the problem
  // Corner residuals (plain, not robustified) at the start and at the
  // solution, over the detections that can be evaluated there.
  double initial_rms_px = 0.0;
  double final_rms_px = 0.0;
};

struct SmoothedKeyframe {
  size_t odometry_index = 0;  // into RunLog::odometry
  double time_s = 0.0;
  Pose2 initial;  // the odometry
  Pose2 pose_map_robot;
  // Over the additive (dx, dy, dyaw), for the selected keyframes.
  std::optional<Eigen::Matrix3d> covariance;
  int detection_groups = 0;
};

// A detection the problem does not use.
struct SkippedDetection {
  size_t detection = 0;  // into RunLog::detections
  std::string reason;    // unknown_camera, unknown_tag, corner_outside_image, ...
  std::string message;
};

struct RunLogSmootherSummary {
  SmootherSummary solve;
  std::vector<SmoothedKeyframe> keyframes;
  std::vector<SmoothedCamera> cameras;  // in the order given
  int odometry_factors = 0;
  int corner_factors = 0;
  int trajectory_factors = 0;
  // ODOM messages outside the trajectory's time span (no constraint there).
  int odometry_outside_trajectory = 0;
  // 2 when detections that could not be evaluated at the initial values
  // (a corner behind the camera) were added after a first solve.
  int stages = 0;
  // final_cost / (residuals - free parameters): about 1 when the noise
  // models describe the data (the cost is then a chi-square draw).
  double cost_per_dof = 0.0;
  std::vector<SkippedDetection> skipped;
  std::map<std::string, int> skipped_by_reason;
  bool covariances_computed = false;
  std::string covariance_message;  // why not, when they were wanted
  double build_time_s = 0.0;
  double covariance_time_s = 0.0;
};

// Throws InputError for invalid options, a log without ODOM messages, a
// camera listed twice or with invalid intrinsics, or a trajectory whose
// times go backwards.
RunLogSmootherSummary SmoothRunLog(const RunLog& log, const TargetModel& target,
                                   const std::vector<SmootherCamera>& cameras,
                                   const RunLogSmootherOptions& options,
                                   const TrajectoryConstraints* trajectory = nullptr);

// The poses of 'trajectory' (time, pose; increasing time) at 'times', as
// camnet::ReplaceOdometryWithTrajectory interpolates them (linear in x, y,
// shortest yaw difference; held at the ends). 'outside', if given, is set
// per time to whether it lies outside the trajectory's span.
std::vector<Pose2> TrajectoryAt(const std::vector<std::pair<double, Pose2>>& trajectory,
                                const std::vector<double>& times,
                                std::vector<bool>* outside = nullptr);

// Covariance over the right perturbation of corner_model.h from one over
// (dt, dw), dw a world-frame rotation vector (ComputeCovariances' SE(3)
// convention): R = Exp(dw) R^ = R^ Exp(R^T dw).
Matrix6d TangentToRightPerturbation(const Pose3& pose, const Matrix6d& tangent_covariance);

}  // namespace sightline::smoother

#endif  // SIGHTLINE_ESTIMATION_SMOOTHER_RUN_LOG_SMOOTHER_H_
