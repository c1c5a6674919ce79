// Intrinsic calibration (pinhole + radial-tangential distortion, the model of
// camera_model.h) from several views of a known board, with OpenCV's
// implementation of Zhang's method (Zhang, "A flexible new technique for
// camera calibration", PAMI 2000) refined by Levenberg-Marquardt over all
// views (cv::calibrateCamera).
//
// Boards:
//  * a chessboard: cv::findChessboardCorners + cv::cornerSubPix, object
//    points on the z = 0 plane, row-major from the first corner OpenCV
//    reports (x along a row of COLS inner corners);
//  * an AprilTag target (the robot's TargetModel or any tag board): the four
//    corners of every detected tag of the target. A non-planar target (the
//    robot's mast) gets its initial camera matrix from the tags seen as
//    separate planar views (cv::initCameraMatrix2D), then one joint
//    calibration over the full target (CALIB_USE_INTRINSIC_GUESS).
#ifndef SIGHTLINE_FRONTENDS_CALIBRATION_INTRINSICS_H_
#define SIGHTLINE_FRONTENDS_CALIBRATION_INTRINSICS_H_

#include <array>
#include <opencv2/core/mat.hpp>
#include <string>
#include <utility>
#include <vector>

#include "estimation/geometry/camera_model.h"
#include "estimation/geometry/pose2.h"
#include "frontends/apriltag/detector.h"
#include "frontends/sensors/robot_model.h"

namespace sightline::calibration {

struct BoardSpec {
  enum class Kind { kChessboard, kTagTarget };
  Kind kind = Kind::kChessboard;
  // Chessboard: inner corners per row (cols) and per column (rows), and the
  // square edge.
  int cols = 0;
  int rows = 0;
  double square_m = 0.0;
  // Tag target.
  TargetModel target;

  std::string Describe() const;  // "chessboard 9x6, square 0.025 m" ...
  bool IsValid(std::string* why) const;
};

// "chessboard:COLSxROWS:SQUARE_M", e.g. "chessboard:9x6:0.025". Throws
// InputError(problem) naming what is wrong.
BoardSpec ParseChessboardSpec(const std::string& text);
BoardSpec TagTargetBoard(const TargetModel& target);

struct IntrinsicsOptions {
  // cv::calibrateCamera flags; 0 estimates fx, fy, cx, cy, k1, k2, p1, p2, k3.
  int calibration_flags = 0;
  // Keep k3 at 0 (adds cv::CALIB_FIX_K3): for lenses with little distortion
  // or few views, where k3 only fits noise.
  bool fix_k3 = false;
  // cornerSubPix: half window (px), iterations and epsilon (the settings of
  // OpenCV's own calibration test, modules/python/test/test_calibration.py).
  int subpix_half_window_px = 5;
  int subpix_max_iterations = 30;
  double subpix_epsilon_px = 0.1;
  // Tag target views with fewer corners are rejected (one tag gives 4).
  int min_tag_points_per_view = 4;
  apriltag::DetectorOptions detector;
  bool IsValid(std::string* why) const;
};

// One image for calibration; an empty 'image' stands for one that could not
// be read (it is rejected with that reason).
struct CalibrationImage {
  std::string name;
  cv::Mat image;
};

struct ViewReport {
  std::string name;
  bool used = false;
  std::string reason;  // why it was rejected
  int points = 0;
  double rms_px = 0.0;  // per-view RMS reprojection error after calibration
};

struct IntrinsicsResult {
  CameraIntrinsics camera;
  double rms_px = 0.0;  // cv::calibrateCamera's overall RMS reprojection error
  int views_used = 0;
  int views_rejected = 0;
  int points = 0;
  std::vector<ViewReport> views;  // one per input, in input order
};

// Throws InputError when no view is usable or the options are invalid.
IntrinsicsResult CalibrateIntrinsics(const std::vector<CalibrationImage>& images,
                                     const BoardSpec& board, const IntrinsicsOptions& options);
// Reads each file as 8-bit grayscale first.
IntrinsicsResult CalibrateIntrinsicsFromFiles(const std::vector<std::string>& paths,
                                              const BoardSpec& board,
                                              const IntrinsicsOptions& options);

// A fixed camera's view of the robot target at a known robot pose.
struct PosedTargetView {
  Pose2 pose_robot;  // in any one frame for all views of the camera
  std::vector<std::pair<int, std::array<Eigen::Vector2d, 4>>> tags;  // id, corners (AprilTag order)
};

// Intrinsics of a fixed camera from views of the robot target at known robot
// poses: every tag corner of every view, placed by its robot pose, becomes a
// point of one non-planar calibration object as large as the stretch of
// path the camera saw, and cv::calibrateCamera fits the camera to it (from
// 'initial', CALIB_USE_INTRINSIC_GUESS). The views of a small target
// metres away, taken one by one, leave the focal length and the distance
// nearly interchangeable (tens of percent in the hospital world); the
// robot's motion between views removes that ambiguity, as a calibration
// rig does (Tsai 1987; Zhang 2000, Sec. 5, non-planar objects). The poses
// need only be consistent over that stretch: odometry will do, and any
// rigid offset is absorbed by the camera's pose (the extrinsic estimate of
// this solve is not used). 'width' x 'height': the image size. Throws
// InputError with fewer than 'min_points' points or when OpenCV fails.
IntrinsicsResult CalibrateIntrinsicsFromPosedViews(const std::vector<PosedTargetView>& views,
                                                   const TargetModel& target, int width, int height,
                                                   const CameraIntrinsics& initial,
                                                   bool fix_k3 = true, int min_points = 24);

}  // namespace sightline::calibration

#endif  // SIGHTLINE_FRONTENDS_CALIBRATION_INTRINSICS_H_
