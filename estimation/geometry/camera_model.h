// Pinhole camera with OpenCV's radial-tangential ("plumb bob") distortion,
// the model cv::calibrateCamera estimates (Brown 1966; OpenCV docs, "Camera
// Calibration and 3D Reconstruction"):
//   x' = X/Z, y' = Y/Z, r^2 = x'^2 + y'^2
//   x'' = x'(1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x'y' + p2 (r^2 + 2 x'^2)
//   y'' = y'(1 + k1 r^2 + k2 r^4 + k3 r^6) + p1 (r^2 + 2 y'^2) + 2 p2 x'y'
//   u = fx x'' + cx,  v = fy y'' + cy
// Points are in the camera frame (x right, y down, z forward). The projection
// is templated so Ceres can differentiate it automatically.
#ifndef SIGHTLINE_ESTIMATION_GEOMETRY_CAMERA_MODEL_H_
#define SIGHTLINE_ESTIMATION_GEOMETRY_CAMERA_MODEL_H_

#include <Eigen/Core>
#include <array>
#include <cmath>

namespace sightline {

struct CameraIntrinsics {
  int width = 0;   // px
  int height = 0;  // px
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::array<double, 5> distortion{};  // k1 k2 p1 p2 k3 (OpenCV order)

  // Parameter block layout used by estimators: fx fy cx cy k1 k2 p1 p2 k3.
  static constexpr int kNumParams = 9;
  std::array<double, kNumParams> Params() const {
    return {fx,           fy, cx, cy, distortion[0], distortion[1], distortion[2], distortion[3],
            distortion[4]};
  }
  bool IsValid() const {
    return width > 0 && height > 0 && fx > 0 && fy > 0 && std::isfinite(cx) && std::isfinite(cy);
  }
  // Horizontal field of view of the undistorted pinhole, rad.
  double HorizontalFov() const { return 2.0 * std::atan2(0.5 * width, fx); }
  bool InImage(const Eigen::Vector2d& uv, double margin_px = 0.0) const {
    return uv.x() >= margin_px && uv.y() >= margin_px && uv.x() <= width - 1 - margin_px &&
           uv.y() <= height - 1 - margin_px;
  }
};

// 'params' as in CameraIntrinsics::Params(); returns false for points at or
// behind the image plane.
template <typename T>
bool ProjectRadTan(const T* params, const T* p_camera, T* uv) {
  using std::abs;
  if (!(p_camera[2] > T(1e-9))) return false;
  const T xp = p_camera[0] / p_camera[2];
  const T yp = p_camera[1] / p_camera[2];
  const T r2 = xp * xp + yp * yp;
  const T& k1 = params[4];
  const T& k2 = params[5];
  const T& p1 = params[6];
  const T& p2 = params[7];
  const T& k3 = params[8];
  const T radial = T(1) + r2 * (k1 + r2 * (k2 + r2 * k3));
  const T xpp = xp * radial + T(2) * p1 * xp * yp + p2 * (r2 + T(2) * xp * xp);
  const T ypp = yp * radial + p1 * (r2 + T(2) * yp * yp) + T(2) * p2 * xp * yp;
  uv[0] = params[0] * xpp + params[2];
  uv[1] = params[1] * ypp + params[3];
  return true;
}

inline bool Project(const CameraIntrinsics& k, const Eigen::Vector3d& p_camera,
                    Eigen::Vector2d* uv) {
  const auto params = k.Params();
  return ProjectRadTan(params.data(), p_camera.data(), uv->data());
}

// Inverts the radial-tangential distortion of ProjectRadTan by fixed-point
// iteration (as OpenCV's undistortPoints does): normalized distorted
// coordinates in, normalized undistorted coordinates (x/z, y/z) out.
inline Eigen::Vector2d UndistortNormalized(const CameraIntrinsics& k,
                                           const Eigen::Vector2d& distorted, int iterations = 50) {
  const auto& d = k.distortion;
  Eigen::Vector2d p = distorted;
  for (int i = 0; i < iterations; ++i) {
    const double x = p.x(), y = p.y();
    const double r2 = x * x + y * y;
    const double radial = 1.0 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
    const double dx = 2.0 * d[2] * x * y + d[3] * (r2 + 2.0 * x * x);
    const double dy = d[2] * (r2 + 2.0 * y * y) + 2.0 * d[3] * x * y;
    p = Eigen::Vector2d((distorted.x() - dx) / radial, (distorted.y() - dy) / radial);
  }
  return p;
}

}  // namespace sightline

#endif  // SIGHTLINE_ESTIMATION_GEOMETRY_CAMERA_MODEL_H_
