// The cross-check of the camera-network EKF, a SLAM trajectory (the RBPF's)
// and the run-log smoother (run_log_smoother.h): per camera, the difference
// of the EKF's and the smoother's extrinsics and its Mahalanobis distance;
// per keyframe, the difference of the trajectory and the smoother's poses.
// A difference is flagged beyond "3 sigma": its squared Mahalanobis distance
// above the chi-square quantile, for its dof, of the probability of a 1-D
// 3-sigma interval (0.9973): 20.06 for a camera (6 dof), 14.16 for a pose (3).
//
// Covariance of a difference. Both estimators use the same detections (and
// the same odometry, or in the RBPF's case the same odometry in its proposal),
// so their errors are positively correlated and the covariance of the
// difference is P_a + P_b - C - C^T, C = cov(e_a, e_b), which neither reports.
// The sum P_a + P_b (C = 0) is conservative: when the smoother is the
// efficient estimate from (at least) the EKF's measurements, C = P_smoother
// (Hausman 1978: the efficient estimator's error is uncorrelated with its
// difference from any other consistent estimator), so the true covariance
// of the difference is P_ekf - P_smoother <= P_ekf + P_smoother. Summing
// understates the distance: a flag means the estimates disagree by more than
// even independent estimates of their stated accuracy would, and an honest
// pair of estimates is not flagged for sharing data.
#ifndef SIGHTLINE_ESTIMATION_SMOOTHER_CROSSCHECK_H_
#define SIGHTLINE_ESTIMATION_SMOOTHER_CROSSCHECK_H_

#include <Eigen/Core>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "estimation/geometry/pose2.h"
#include "estimation/geometry/pose3.h"
#include "estimation/smoother/run_log_smoother.h"
#include "frontends/sensors/robot_model.h"

namespace sightline::smoother {

using Vector6d = Eigen::Matrix<double, 6, 1>;

// The probability of a 1-D 3-sigma interval.
inline constexpr double kThreeSigmaProbability = 0.9973;
// chi^2 quantile of kThreeSigmaProbability for 'dof' (camnet/chi_square.h).
double ThreeSigmaThreshold(int dof);

struct CameraComparison {
  std::string id;
  // smoother = ekf (+) difference, the right perturbation of corner_model.h
  // at the EKF's estimate (camnet::CameraPoseError).
  Vector6d difference = Vector6d::Zero();
  double position_difference_m = 0.0;
  double rotation_difference_rad = 0.0;
  // difference^T (P_ekf + P_smoother)^-1 difference (6 dof); see the top.
  double mahalanobis_sq = 0.0;
  bool flagged = false;
};

// Both covariances over the right perturbation (the EKF's camera_covariance,
// SmoothedCamera::covariance); the smoother's is taken at the EKF's estimate
// (the two linearization points differ by 'difference', a first-order effect).
CameraComparison CompareCameras(const std::string& id, const Pose3& ekf,
                                const Matrix6d& ekf_covariance, const Pose3& smoother,
                                const Matrix6d& smoother_covariance);

struct PoseComparison {
  size_t keyframe = 0;  // into RunLogSmootherSummary::keyframes
  double time_s = 0.0;
  Eigen::Vector3d difference = Eigen::Vector3d::Zero();  // smoother - trajectory, yaw wrapped
  double translation_m = 0.0;
  double rotation_rad = 0.0;
  // With the keyframe's marginal (when the smoother computed one) plus the
  // trajectory's own covariance (3 dof).
  std::optional<double> mahalanobis_sq;
  bool flagged = false;
};

struct TrajectoryComparison {
  std::vector<PoseComparison> poses;  // keyframes inside the trajectory's span
  int outside = 0;                    // keyframes outside it, not compared
  double translation_mean_m = 0.0, translation_max_m = 0.0;
  double rotation_mean_rad = 0.0, rotation_max_rad = 0.0;
  int with_covariance = 0;
  double mahalanobis_sq_max = 0.0;
  int flagged = 0;
};

// 'trajectory': (time, pose_map_robot), increasing time, interpolated to the
// keyframes' stamps (TrajectoryAt). Its own error is modelled as the random
// walk of 'trajectory_noise' (Table 5.6 per ODOM increment, composed from
// the first ODOM message to each keyframe over 'odometry_times', the log's
// ODOM stamps); without it the trajectory counts as exact.
TrajectoryComparison CompareTrajectory(const RunLogSmootherSummary& smoothed,
                                       const std::vector<std::pair<double, Pose2>>& trajectory,
                                       const std::vector<double>& odometry_times,
                                       const std::optional<OdometryNoise>& trajectory_noise);

// Mean, median and maximum of some errors (zeros when empty).
struct Spread {
  int count = 0;
  double mean = 0.0, median = 0.0, max = 0.0;
};
Spread SpreadOf(std::vector<double> values);

}  // namespace sightline::smoother

#endif  // SIGHTLINE_ESTIMATION_SMOOTHER_CROSSCHECK_H_
