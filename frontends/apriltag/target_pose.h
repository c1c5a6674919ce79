// Pose of the robot target in a camera from all visible tag corners jointly,
// with its covariance (issue #4, item 3).
//
// Method: perspective-n-point. An OpenCV solver gives the initial pose
// (IPPE, Collins & Bartoli 2014, when the points are coplanar, e.g. one tag,
// returning both of its mirror solutions; SQPnP, Terzakis & Lourakis 2020,
// otherwise); each start is refined by Levenberg-Marquardt on the
// reprojection error through the full radial-tangential camera model
// (camera_model.h), and the refined start with the lowest cost wins.
//
// Parameterization (the same as the covariance of cameras.yaml):
//   t_camera_target = t_hat + dt                (dt in the camera frame, m)
//   R_camera_target = R_hat * Exp(dtheta)       (perturbation on the right,
//                                                i.e. in the target frame, rad)
//   delta = (dt_x, dt_y, dt_z, dtheta_x, dtheta_y, dtheta_z): translation
//   first, then rotation.
// The covariance is the Gauss-Newton one at the optimum,
//   Cov(delta) = sigma_px^2 (J^T J)^-1,   J = d(projected corners)/d(delta),
// i.e. independent isotropic pixel noise of 'pixel_noise_stddev_px' on
// every corner coordinate (Hartley & Zisserman, 2nd ed., Sec. 5.2.3).
//
// The target frame is the frame the TargetModel's tag poses are given in
// (the robot frame for the shipped worlds).
#ifndef SIGHTLINE_FRONTENDS_APRILTAG_TARGET_POSE_H_
#define SIGHTLINE_FRONTENDS_APRILTAG_TARGET_POSE_H_

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "estimation/geometry/camera_model.h"
#include "estimation/geometry/pose3.h"
#include "frontends/sensors/robot_model.h"

namespace sightline::apriltag {

// The four corners of one tag as observed, in AprilTag's corner order and
// OpenCV's pixel convention (detector.h).
struct TagCorners {
  int tag_id = -1;
  std::array<Eigen::Vector2d, 4> corners_px;
};

struct PnpOptions {
  // Corner noise assumed for the covariance (px, per coordinate).
  double pixel_noise_stddev_px = 0.5;
  int max_iterations = 50;
  // A point set whose second principal extent (object points) is below this
  // fraction of the first is collinear: no pose.
  double collinearity_tolerance = 1e-6;
  bool IsValid(std::string* why) const;
};

enum class PnpStatus {
  kOk,
  kTooFewPoints,  // fewer than 4 points
  kDegenerate,    // collinear object or image points, or a singular J^T J
  kNoSolution,    // no start gave a pose with every point in front
};
const char* PnpStatusName(PnpStatus status);

struct PnpResult {
  PnpStatus status = PnpStatus::kNoSolution;
  std::string message;  // why, when status != kOk
  Pose3 pose_camera_target = Pose3::Identity();
  // Over delta = (dt, dtheta), see the top of this file.
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  int num_points = 0;
  int num_tags = 0;           // EstimateTargetPose: tags used
  int num_ignored_tags = 0;   // EstimateTargetPose: not in the target, or repeated
  double initial_rms_px = 0;  // of the best start, before refinement
  double rms_px = 0;          // final RMS reprojection error (per coordinate pair)
  int iterations = 0;         // LM iterations of the winning start
  bool ok() const { return status == PnpStatus::kOk; }
};

// 'points_target' and 'pixels' are parallel. Never throws for bad geometry:
// the status says what went wrong.
PnpResult SolvePnp(const CameraIntrinsics& camera,
                   const std::vector<Eigen::Vector3d>& points_target,
                   const std::vector<Eigen::Vector2d>& pixels, const PnpOptions& options);

// All corners of the tags of 'target' among 'tags' jointly. Tags the target
// does not have, and repeats of a tag id, are ignored and counted.
PnpResult EstimateTargetPose(const CameraIntrinsics& camera, const TargetModel& target,
                             const std::vector<TagCorners>& tags, const PnpOptions& options);

// Error of an estimate against the truth in the parameterization above:
// (t_true - t_hat, Log(R_hat^T R_true)).
Eigen::Matrix<double, 6, 1> PoseError(const Pose3& estimate, const Pose3& truth);

}  // namespace sightline::apriltag

#endif  // SIGHTLINE_FRONTENDS_APRILTAG_TARGET_POSE_H_
