// The measurement model of the camera-network EKF: tag corners of the robot
// target projected into a fixed camera, with the Jacobians the filter and the
// pose solver need, plus the checks a detection must pass before it is used.
//
// Camera pose perturbation (used by the EKF state, its covariance and
// cameras.yaml): for T_frame_camera = (R, t),
//   t = t_hat + dp            (dp in the frame's coordinates)
//   R = R_hat Exp(dtheta)     (dtheta a rotation vector in the camera frame:
//                              a right perturbation)
// so delta = (dp, dtheta), 6 numbers.
#ifndef SIGHTLINE_ESTIMATION_CAMNET_CORNER_MODEL_H_
#define SIGHTLINE_ESTIMATION_CAMNET_CORNER_MODEL_H_

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "estimation/geometry/camera_model.h"
#include "estimation/geometry/pose2.h"
#include "estimation/geometry/pose3.h"

namespace sightline::camnet {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

// ProjectRadTan (estimation/geometry/camera_model.h) and its analytic
// Jacobian d uv / d p_camera (2x3). Returns false for points at or behind
// the image plane.
bool ProjectWithJacobian(const CameraIntrinsics& k, const Eigen::Vector3d& p_camera,
                         Eigen::Vector2d* uv, Eigen::Matrix<double, 2, 3>* d_uv_d_p);

// d p_camera / d (dp, dtheta) for p_camera = R^T (p_frame - t), evaluated at
// the current p_camera: [-R^T, [p_camera]x] (3x6). d p_camera / d p_frame is R^T.
Eigen::Matrix<double, 3, 6> PointInCameraJacobian(const Pose3& pose_frame_camera,
                                                  const Eigen::Vector3d& p_camera);

// The stacked pixels h of 'points_robot' (target points in the robot frame,
// z = 0 at the floor) seen by the camera at 'pose_map_camera' while the robot
// is at 'pose_map_robot', with d h / d (dx, dy, dyaw) (2n x 3, the robot's
// additive perturbation) and d h / d (dp, dtheta) (2n x 6). False when a
// point is at or behind the image plane.
//   p_map = R_z(yaw) p_robot + (x, y, 0),  p_camera = R^T (p_map - t),
//   d p_camera / d (x, y, yaw) = R^T [e_x, e_y, e_z x (R_z(yaw) p_robot)].
bool PredictCorners(const Pose2& pose_map_robot, const Pose3& pose_map_camera,
                    const CameraIntrinsics& intrinsics,
                    const std::vector<Eigen::Vector3d>& points_robot, Eigen::VectorXd* h,
                    Eigen::MatrixXd* h_robot, Eigen::MatrixXd* h_camera);

// The robot pose one camera's corner pixels imply on their own, with the
// camera held at its estimate: Gauss-Newton on the reprojection error over
// the robot's (x, y, yaw) from 'guess' (the target's height and the floor
// plane fix the rest). The covariance over the additive (dx, dy, dyaw)
// propagates both the pixel noise and the camera's own uncertainty (right
// perturbation), A (sigma^2 I + H_c P_c H_c^T) A^T with
// A = (H_r^T H_r)^-1 H_r^T: a landmark measurement of the robot, as a
// calibrated camera of the network gives it (Meger et al. 2008, Sec. III;
// the robot's correlation with the camera estimate is not modelled). False
// (with 'why') when a point falls behind the camera, the pixels do not
// determine the pose, or Gauss-Newton does not converge.
struct ImpliedRobotPose {
  Pose2 pose_map_robot;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
};
bool RobotPoseFromCamera(const Pose3& pose_map_camera, const Matrix6d& camera_covariance,
                         const CameraIntrinsics& intrinsics,
                         const std::vector<Eigen::Vector3d>& points_robot,
                         const std::vector<Eigen::Vector2d>& pixels_px, double pixel_stddev_px,
                         const Pose2& guess, ImpliedRobotPose* result, std::string* why);

// pose (+) delta with the perturbation above.
Pose3 RetractCameraPose(const Pose3& pose_frame_camera, const Vector6d& delta);
// The delta with truth = estimate (+) delta (estimation error, for NEES).
Vector6d CameraPoseError(const Pose3& estimate, const Pose3& truth);

// Normalized undistorted image coordinates of a pixel (fixed-point inversion
// of the radial-tangential model, as OpenCV's undistortPoints).
Eigen::Vector2d UndistortPixel(const CameraIntrinsics& k, const Eigen::Vector2d& uv);

// A set of four tag corners from which no pose can be computed: two corners
// (nearly) coincide, or three are (nearly) collinear. 'min_spread_px' is the
// smallest admissible distance of any corner from the line through two
// others. On true, 'why' says which.
bool CornersDegenerate(const std::array<Eigen::Vector2d, 4>& corners_px, double min_spread_px,
                       std::string* why);

}  // namespace sightline::camnet

#endif  // SIGHTLINE_ESTIMATION_CAMNET_CORNER_MODEL_H_
