#include "estimation/smoother/crosscheck.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <limits>
#include <numeric>
#include <utility>

#include "estimation/camnet/chi_square.h"
#include "estimation/camnet/corner_model.h"
#include "estimation/geometry/statistics.h"

namespace sightline::smoother {

namespace {

// x^T S^-1 x for a symmetric positive (semi-)definite S; infinite when S is
// singular along x.
template <int N>
double MahalanobisSq(const Eigen::Matrix<double, N, 1>& x, const Eigen::Matrix<double, N, N>& s) {
  const Eigen::LDLT<Eigen::Matrix<double, N, N>> ldlt(s);
  if (ldlt.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
  return x.dot(ldlt.solve(x));
}

}  // namespace

double ThreeSigmaThreshold(int dof) {
  return camnet::ChiSquareQuantile(kThreeSigmaProbability, static_cast<double>(dof));
}

CameraComparison CompareCameras(const std::string& id, const Pose3& ekf,
                                const Matrix6d& ekf_covariance, const Pose3& smoother,
                                const Matrix6d& smoother_covariance) {
  CameraComparison c;
  c.id = id;
  c.difference = camnet::CameraPoseError(ekf, smoother);
  c.position_difference_m = c.difference.head<3>().norm();
  c.rotation_difference_rad = c.difference.tail<3>().norm();
  // The sum of both covariances: conservative for estimates that share data
  // (crosscheck.h).
  c.mahalanobis_sq = MahalanobisSq<6>(c.difference, ekf_covariance + smoother_covariance);
  c.flagged = !(c.mahalanobis_sq <= ThreeSigmaThreshold(6));
  return c;
}

TrajectoryComparison CompareTrajectory(const RunLogSmootherSummary& smoothed,
                                       const std::vector<std::pair<double, Pose2>>& trajectory,
                                       const std::vector<double>& odometry_times,
                                       const std::optional<OdometryNoise>& trajectory_noise) {
  TrajectoryComparison out;
  if (smoothed.keyframes.empty() || trajectory.empty()) return out;
  // The trajectory at every ODOM stamp (for its random-walk covariance) and
  // so at every keyframe.
  std::vector<bool> outside;
  const std::vector<Pose2> at_odometry = TrajectoryAt(trajectory, odometry_times, &outside);
  const double threshold = ThreeSigmaThreshold(3);
  // The random walk from the first ODOM message, composed keyframe to
  // keyframe: S_b = F S_a F^T + S_ab, with S_ab the segment's covariance in
  // the frame of a (ComposeOdometry's, rotated back from its end frame).
  Eigen::Matrix3d walk = Eigen::Matrix3d::Zero();
  size_t walk_at = 0;
  for (size_t i = 0; i < smoothed.keyframes.size(); ++i) {
    const SmoothedKeyframe& kf = smoothed.keyframes[i];
    const size_t k = kf.odometry_index;
    if (k >= at_odometry.size()) continue;
    if (trajectory_noise.has_value() && k > walk_at) {
      const RelativeMotion m = ComposeOdometry(at_odometry, walk_at, k, *trajectory_noise, 0.0);
      // Back from the g2o error frame (R_z^T dt) to the frame of the segment's start.
      Eigen::Matrix3d back = Eigen::Matrix3d::Identity();
      back.topLeftCorner<2, 2>() = m.measurement.rotation();
      const Eigen::Matrix3d segment_local = back * m.covariance * back.transpose();
      // In the map frame: the start's rotation; F moves the start's error.
      const Pose2& start = at_odometry[walk_at];
      Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
      r.topLeftCorner<2, 2>() = start.rotation();
      const Eigen::Vector2d lever = at_odometry[k].translation() - start.translation();
      Eigen::Matrix3d f = Eigen::Matrix3d::Identity();
      f(0, 2) = -lever.y();
      f(1, 2) = lever.x();
      walk = f * walk * f.transpose() + r * segment_local * r.transpose();
      walk_at = k;
    }
    if (outside[k]) {
      ++out.outside;
      continue;
    }
    PoseComparison p;
    p.keyframe = i;
    p.time_s = kf.time_s;
    const Pose2& t = at_odometry[k];
    p.difference = Eigen::Vector3d(kf.pose_map_robot.x - t.x, kf.pose_map_robot.y - t.y,
                                   NormalizeAngle(kf.pose_map_robot.yaw - t.yaw));
    p.translation_m = p.difference.head<2>().norm();
    p.rotation_rad = std::abs(p.difference.z());
    if (kf.covariance.has_value()) {
      p.mahalanobis_sq = MahalanobisSq<3>(p.difference, Eigen::Matrix3d(*kf.covariance + walk));
      p.flagged = !(*p.mahalanobis_sq <= threshold);
      ++out.with_covariance;
      out.mahalanobis_sq_max = std::max(out.mahalanobis_sq_max, *p.mahalanobis_sq);
      out.flagged += p.flagged ? 1 : 0;
    }
    out.translation_mean_m += p.translation_m;
    out.rotation_mean_rad += p.rotation_rad;
    out.translation_max_m = std::max(out.translation_max_m, p.translation_m);
    out.rotation_max_rad = std::max(out.rotation_max_rad, p.rotation_rad);
    out.poses.push_back(p);
  }
  if (!out.poses.empty()) {
    out.translation_mean_m /= static_cast<double>(out.poses.size());
    out.rotation_mean_rad /= static_cast<double>(out.poses.size());
  }
  return out;
}

Spread SpreadOf(std::vector<double> values) {
  Spread s;
  s.count = static_cast<int>(values.size());
  if (values.empty()) return s;
  s.mean = std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(values.size());
  s.max = *std::max_element(values.begin(), values.end());
  s.median = Median(std::move(values));
  return s;
}

}  // namespace sightline::smoother
