// Synthetic camera images of the robot target: what a network camera sees of
// the AprilTags on the robot, so that the real detector (frontends/apriltag)
// runs in the simulated pipeline too.
//
// The image is rendered by inverse mapping: every pixel sample is turned into
// a camera ray through the true camera model (the radial-tangential
// distortion of camera_model.h inverted by Newton's method), the ray is
// intersected with the plane of each tag facing the camera, and the nearest
// hit takes the colour of the tag bitmap cell it falls in. Looking up the
// cell of the hit point is nearest-neighbour upscaling of the bitmap to any
// resolution, so cell edges stay sharp until the pixel integration. Each
// pixel averages supersampling x supersampling stratified samples (a box
// filter over the pixel's area), then the image gets a Gaussian blur (the
// lens) and additive Gaussian noise (the sensor), drawn from a seeded Rng.
//
// Pixel convention: OpenCV's (pixel (i, j) covers [i - 0.5, i + 0.5] x
// [j - 0.5, j + 0.5]), so a corner projected by camera_model.h at (u, v) is
// where the detector (detector.h, same convention) should find it.
#ifndef SIGHTLINE_FRONTENDS_SIM_RENDER_H_
#define SIGHTLINE_FRONTENDS_SIM_RENDER_H_

#include <map>
#include <opencv2/core/mat.hpp>
#include <string>

#include "estimation/geometry/camera_model.h"
#include "estimation/geometry/pose3.h"
#include "estimation/geometry/random.h"
#include "frontends/sensors/robot_model.h"

namespace sightline::sim {

// Tag bitmaps of one family, one pixel per bit cell, white margin included
// (the layout of github.com/AprilRobotics/apriltag-imgs).
class TagBitmaps {
 public:
  // The black square spans 'width_at_border' of the 'total_width' cells
  // across a bitmap (tag36h11: 8 of 10), centred; AprilTag's tag size is the
  // black square's edge.
  TagBitmaps(int total_width, int width_at_border);

  // Loads every tag36_11_NNNNN.png in 'dir' (tag36h11 ids from the file
  // names). Throws InputError when the folder holds none, or a bitmap is not
  // 10x10.
  static TagBitmaps LoadTag36h11(const std::string& dir);

  // 'bitmap': total_width x total_width, 8-bit gray, 1 channel.
  void Add(int id, const cv::Mat& bitmap);
  const cv::Mat* Find(int id) const;
  int total_width() const { return total_width_; }
  int width_at_border() const { return width_at_border_; }
  size_t size() const { return bitmaps_.size(); }

 private:
  int total_width_;
  int width_at_border_;
  std::map<int, cv::Mat> bitmaps_;
};

struct RenderOptions {
  int supersampling = 4;       // samples per pixel along each axis
  double blur_sigma_px = 0.6;  // Gaussian blur after integration; 0 = none
  double noise_stddev = 2.0;   // additive Gaussian noise, gray levels
  double background = 128.0;   // gray level where no tag is hit
  double black = 25.0;         // gray level of the tag's black cells
  double white = 230.0;        // and of its white cells (paper)
  bool IsValid(std::string* why) const;
};

struct RenderReport {
  int tags_drawn = 0;  // tags facing the camera with some part in the image
};

// Renders 'camera's view of 'target' at 'pose_camera_target' (the target
// frame is the frame of the tag poses, the robot frame). 8-bit, 1 channel,
// camera.width x camera.height. Throws InputError for invalid options or
// intrinsics, or a facing tag that 'bitmaps' has no bitmap for. 'rng' may be
// null for a noise-free image.
cv::Mat RenderTargetView(const CameraIntrinsics& camera, const Pose3& pose_camera_target,
                         const TargetModel& target, const TagBitmaps& bitmaps,
                         const RenderOptions& options, Rng* rng, RenderReport* report = nullptr);

// Undistorted normalized coordinates (x/z, y/z) of pixel 'uv' (inverse of
// ProjectRadTan, Newton's method). False when it does not converge (far
// outside the model's monotonic region).
bool UnprojectRadTan(const CameraIntrinsics& camera, const Eigen::Vector2d& uv, Eigen::Vector2d* xy,
                     Eigen::Matrix2d* d_xy_d_uv = nullptr);

}  // namespace sightline::sim

#endif  // SIGHTLINE_FRONTENDS_SIM_RENDER_H_
