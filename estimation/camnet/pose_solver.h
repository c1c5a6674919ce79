// A small perspective-n-point solver for the EKF's camera initialization:
// the pose of a camera of known intrinsics in a rigid frame (the robot's)
// from pixels of points known in that frame. Gauss-Newton with Levenberg
// damping on the reprojection error over the right perturbation of
// corner_model.h, started from one or more guesses; the covariance is the
// Gauss-Newton one, sigma^2 (J^T J)^-1 (Hartley & Zisserman 2004, Sec. 5.2).
// Initial guesses for one tag come from the plane-to-image homography (Zhang
// 2000, Sec. 3.1) and its mirror solution, the second local minimum of a
// planar target seen from afar (Schweighofer & Pinz 2006).
//
// (The AprilTag frontend has its own, public PnP; this one exists so the
// estimator does not depend on the frontend.)
#ifndef SIGHTLINE_ESTIMATION_CAMNET_POSE_SOLVER_H_
#define SIGHTLINE_ESTIMATION_CAMNET_POSE_SOLVER_H_

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "estimation/camnet/corner_model.h"

namespace sightline::camnet {

struct PoseSolverOptions {
  int max_iterations = 50;
  // Stop when the step is below this (m and rad).
  double step_tolerance = 1e-10;
  // J^T J whose smallest eigenvalue is below this fraction of its largest is
  // rank deficient: the points do not determine the pose.
  double min_relative_eigenvalue = 1e-12;
};

struct PoseSolution {
  bool converged = false;
  Pose3 pose_frame_camera = Pose3::Identity();
  Matrix6d covariance = Matrix6d::Zero();  // over (dp, dtheta) of corner_model.h
  double rms_px = 0.0;
  // Reprojection cost of the best distinct other local minimum over that of
  // the solution (infinity when every guess converged to the same pose). A
  // small tag seen nearly head-on has two minima of similar cost (Schweighofer
  // & Pinz 2006); a ratio near 1 means the pixels do not tell them apart.
  double ambiguity_ratio = 0.0;
  int iterations = 0;
  std::string message;  // why it failed, or how it ended
};

// 'points_frame' and 'pixels_px' are parallel (at least 4 points). Each guess
// is refined; the one with the lowest reprojection error wins among those
// 'admissible' accepts (all when it is empty).
PoseSolution SolveCameraPose(const CameraIntrinsics& intrinsics,
                             const std::vector<Eigen::Vector3d>& points_frame,
                             const std::vector<Eigen::Vector2d>& pixels_px, double pixel_stddev_px,
                             const std::vector<Pose3>& guesses_frame_camera,
                             const PoseSolverOptions& options = {},
                             const std::function<bool(const Pose3&)>& admissible = nullptr);

// Candidate poses T_camera_tag of a square tag of edge 'size_m' from its four
// corners in AprilTag order (robot_model.h TargetModel::TagCornersInTag):
// the homography solution and its mirror. Empty when the homography fails.
std::vector<Pose3> TagPoseGuesses(const CameraIntrinsics& intrinsics,
                                  const std::array<Eigen::Vector2d, 4>& corners_px, double size_m);

}  // namespace sightline::camnet

#endif  // SIGHTLINE_ESTIMATION_CAMNET_POSE_SOLVER_H_
