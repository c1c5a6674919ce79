#include "frontends/apriltag/target_pose.h"

#include <ceres/jet.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <set>

namespace sightline::apriltag {

namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Jet6 = ceres::Jet<double, 6>;

Eigen::Matrix3d ExpSo3(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-12) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

Eigen::Vector3d LogSo3(const Eigen::Matrix3d& r) {
  const Eigen::AngleAxisd aa(r);
  return aa.angle() * aa.axis();
}

// Residuals uv_i - pi(R X_i + t) and their Jacobian with respect to delta at
// delta = 0 (forward-mode autodiff through ProjectRadTan; the first-order
// rotation R (X + dtheta x X) has the exact derivative of R Exp(dtheta) X).
// Returns false when a point is not in front of the camera.
bool Linearize(const std::array<double, CameraIntrinsics::kNumParams>& params,
               const std::vector<Eigen::Vector3d>& points,
               const std::vector<Eigen::Vector2d>& pixels, const Eigen::Matrix3d& r,
               const Eigen::Vector3d& t, Eigen::VectorXd* residuals, Eigen::MatrixXd* jacobian) {
  const size_t n = points.size();
  residuals->resize(static_cast<Eigen::Index>(2 * n));
  if (jacobian) jacobian->resize(static_cast<Eigen::Index>(2 * n), 6);
  Jet6 k[CameraIntrinsics::kNumParams];
  for (int i = 0; i < CameraIntrinsics::kNumParams; ++i)
    k[i] = Jet6(params[static_cast<size_t>(i)]);
  Jet6 dt[3], dw[3];
  for (int i = 0; i < 3; ++i) {
    dt[i] = Jet6(0.0, i);
    dw[i] = Jet6(0.0, 3 + i);
  }
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d& x = points[i];
    const Eigen::Vector3d p0 = r * x + t;
    // dtheta x X
    const Jet6 c[3] = {dw[1] * x.z() - dw[2] * x.y(), dw[2] * x.x() - dw[0] * x.z(),
                       dw[0] * x.y() - dw[1] * x.x()};
    Jet6 p[3];
    for (int a = 0; a < 3; ++a) {
      p[a] = Jet6(p0[a]) + dt[a] + r(a, 0) * c[0] + r(a, 1) * c[1] + r(a, 2) * c[2];
    }
    Jet6 uv[2];
    if (!ProjectRadTan(k, p, uv)) return false;
    const Eigen::Index row = static_cast<Eigen::Index>(2 * i);
    (*residuals)[row] = pixels[i].x() - uv[0].a;
    (*residuals)[row + 1] = pixels[i].y() - uv[1].a;
    if (jacobian) {
      jacobian->row(row) = uv[0].v.transpose();
      jacobian->row(row + 1) = uv[1].v.transpose();
    }
  }
  return true;
}

struct Refined {
  bool ok = false;
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  double initial_cost = 0, cost = 0;  // sum of squared residuals
  int iterations = 0;
};

// Levenberg-Marquardt (Marquardt 1963, diagonal scaling of J^T J; the
// damping schedule of Madsen, Nielsen & Tingleff, "Methods for non-linear
// least squares problems", 2004, Sec. 3.2).
Refined RefineLm(const std::array<double, CameraIntrinsics::kNumParams>& params,
                 const std::vector<Eigen::Vector3d>& points,
                 const std::vector<Eigen::Vector2d>& pixels, Eigen::Matrix3d r, Eigen::Vector3d t,
                 int max_iterations) {
  Refined out;
  Eigen::VectorXd res;
  Eigen::MatrixXd jac;
  if (!Linearize(params, points, pixels, r, t, &res, &jac)) return out;
  out.initial_cost = res.squaredNorm();
  double cost = out.initial_cost;
  double lambda = 1e-3, nu = 2.0;
  int it = 0;
  for (; it < max_iterations; ++it) {
    const Matrix6d h = jac.transpose() * jac;
    const Vector6d g = jac.transpose() * res;
    if (g.lpNorm<Eigen::Infinity>() < 1e-12) break;
    Matrix6d damped = h;
    damped.diagonal() += lambda * h.diagonal().cwiseMax(1e-12);
    const Vector6d delta = damped.ldlt().solve(g);
    const Eigen::Vector3d t_new = t + delta.head<3>();
    const Eigen::Matrix3d r_new = r * ExpSo3(delta.tail<3>());
    Eigen::VectorXd res_new;
    Eigen::MatrixXd jac_new;
    const bool in_front = Linearize(params, points, pixels, r_new, t_new, &res_new, &jac_new);
    const double cost_new = in_front ? res_new.squaredNorm() : INFINITY;
    if (cost_new < cost) {
      const bool small_step =
          delta.norm() < 1e-12 * (t.norm() + 1e-12) || cost - cost_new < 1e-14 * cost;
      r = r_new;
      t = t_new;
      res = res_new;
      jac = jac_new;
      cost = cost_new;
      lambda = std::max(lambda / 3.0, 1e-12);
      nu = 2.0;
      if (small_step) break;
    } else {
      lambda *= nu;
      nu *= 2.0;
      if (lambda > 1e12) break;
    }
  }
  out.ok = true;
  out.r = r;
  out.t = t;
  out.cost = cost;
  out.iterations = it;
  return out;
}

// Ratios of the principal extents of a point set (sqrt of the scatter
// matrix eigenvalues, largest first).
template <int D>
Eigen::Matrix<double, D, 1> PrincipalExtents(const std::vector<Eigen::Matrix<double, D, 1>>& pts) {
  Eigen::Matrix<double, D, 1> mean = Eigen::Matrix<double, D, 1>::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Eigen::Matrix<double, D, D> s = Eigen::Matrix<double, D, D>::Zero();
  for (const auto& p : pts) s += (p - mean) * (p - mean).transpose();
  Eigen::Matrix<double, D, 1> ev =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, D, D>>(s).eigenvalues().reverse();
  return ev.cwiseMax(0.0).cwiseSqrt();
}

PnpResult Fail(PnpStatus status, const std::string& message, int n) {
  PnpResult r;
  r.status = status;
  r.message = message;
  r.num_points = n;
  return r;
}

}  // namespace

const char* PnpStatusName(PnpStatus status) {
  switch (status) {
    case PnpStatus::kOk:
      return "ok";
    case PnpStatus::kTooFewPoints:
      return "too_few_points";
    case PnpStatus::kDegenerate:
      return "degenerate";
    case PnpStatus::kNoSolution:
      return "no_solution";
  }
  return "unknown";
}

bool PnpOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& s) {
    if (why) *why = s;
    return false;
  };
  if (!(pixel_noise_stddev_px > 0.0) || !std::isfinite(pixel_noise_stddev_px))
    return fail("pixel_noise_stddev_px must be > 0");
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (!(collinearity_tolerance > 0.0) || !(collinearity_tolerance < 1.0))
    return fail("collinearity_tolerance must be in (0, 1)");
  return true;
}

Vector6d PoseError(const Pose3& estimate, const Pose3& truth) {
  Vector6d e;
  e.head<3>() = truth.translation() - estimate.translation();
  e.tail<3>() = LogSo3(estimate.rotation().transpose() * truth.rotation());
  return e;
}

PnpResult SolvePnp(const CameraIntrinsics& camera,
                   const std::vector<Eigen::Vector3d>& points_target,
                   const std::vector<Eigen::Vector2d>& pixels, const PnpOptions& options) {
  const int n = static_cast<int>(points_target.size());
  std::string why;
  if (!options.IsValid(&why)) return Fail(PnpStatus::kNoSolution, "invalid options: " + why, n);
  if (pixels.size() != points_target.size()) {
    return Fail(PnpStatus::kNoSolution,
                std::to_string(pixels.size()) + " pixels for " + std::to_string(n) + " points", n);
  }
  if (!camera.IsValid()) return Fail(PnpStatus::kNoSolution, "invalid camera intrinsics", n);
  for (size_t i = 0; i < pixels.size(); ++i) {
    if (!points_target[i].allFinite() || !pixels[i].allFinite())
      return Fail(PnpStatus::kNoSolution, "non-finite point " + std::to_string(i), n);
  }
  if (n < 4) {
    return Fail(PnpStatus::kTooFewPoints,
                "a pose needs at least 4 points, got " + std::to_string(n), n);
  }
  const Eigen::Vector3d ext3 = PrincipalExtents<3>(points_target);
  if (!(ext3[1] > options.collinearity_tolerance * ext3[0])) {
    return Fail(PnpStatus::kDegenerate, "the object points are collinear (or all equal)", n);
  }
  const Eigen::Vector2d ext2 = PrincipalExtents<2>(pixels);
  if (!(ext2[1] > options.collinearity_tolerance * ext2[0])) {
    return Fail(PnpStatus::kDegenerate,
                "the image points are collinear (the target is seen edge-on)", n);
  }
  const bool coplanar = ext3[2] <= 1e-9 * ext3[0];

  // Starting poses from OpenCV.
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  for (int i = 0; i < n; ++i) {
    obj.emplace_back(points_target[i].x(), points_target[i].y(), points_target[i].z());
    img.emplace_back(pixels[i].x(), pixels[i].y());
  }
  const cv::Matx33d k(camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
  const std::vector<double> dist(camera.distortion.begin(), camera.distortion.end());
  std::vector<std::pair<Eigen::Matrix3d, Eigen::Vector3d>> starts;
  auto add_starts = [&](int method) {
    std::vector<cv::Mat> rvecs, tvecs;
    try {
      cv::solvePnPGeneric(obj, img, k, dist, rvecs, tvecs, false,
                          static_cast<cv::SolvePnPMethod>(method));
    } catch (const cv::Exception&) {
      return;  // this solver cannot handle the set; the others may
    }
    for (size_t s = 0; s < rvecs.size(); ++s) {
      cv::Mat rm;
      cv::Rodrigues(rvecs[s], rm);
      Eigen::Matrix3d r;
      cv::cv2eigen(rm, r);
      Eigen::Vector3d t;
      cv::Mat tv;
      tvecs[s].convertTo(tv, CV_64F);
      t << tv.at<double>(0), tv.at<double>(1), tv.at<double>(2);
      if (r.allFinite() && t.allFinite()) starts.emplace_back(r, t);
    }
  };
  if (coplanar) add_starts(cv::SOLVEPNP_IPPE);
  add_starts(cv::SOLVEPNP_SQPNP);
  if (starts.empty()) add_starts(cv::SOLVEPNP_ITERATIVE);

  const auto params = camera.Params();
  Refined best;
  for (const auto& [r0, t0] : starts) {
    const Refined refined = RefineLm(params, points_target, pixels, r0, t0, options.max_iterations);
    if (refined.ok && (!best.ok || refined.cost < best.cost)) best = refined;
  }
  if (!best.ok) {
    return Fail(PnpStatus::kNoSolution,
                "no pose puts every point in front of the camera (" +
                    std::to_string(starts.size()) + " starts tried)",
                n);
  }

  Eigen::VectorXd res;
  Eigen::MatrixXd jac;
  Linearize(params, points_target, pixels, best.r, best.t, &res, &jac);
  const Matrix6d h = jac.transpose() * jac;
  // Conditioning after Jacobi scaling, so that metres and radians compare.
  const Vector6d d = h.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
  const Matrix6d scaled = d.asDiagonal() * h * d.asDiagonal();
  const double min_eig = Eigen::SelfAdjointEigenSolver<Matrix6d>(scaled).eigenvalues()[0];
  if (!(min_eig > 1e-10)) {
    return Fail(PnpStatus::kDegenerate,
                "the pose is not observable from these points (J^T J is singular)", n);
  }
  PnpResult out;
  out.status = PnpStatus::kOk;
  out.num_points = n;
  out.pose_camera_target.linear() = best.r;
  out.pose_camera_target.translation() = best.t;
  const double var = options.pixel_noise_stddev_px * options.pixel_noise_stddev_px;
  // (J^T J)^-1 through the scaled matrix for accuracy.
  out.covariance = var * (d.asDiagonal() * scaled.inverse() * d.asDiagonal());
  out.covariance = 0.5 * (out.covariance + out.covariance.transpose()).eval();
  out.initial_rms_px = std::sqrt(best.initial_cost / n);
  out.rms_px = std::sqrt(best.cost / n);
  out.iterations = best.iterations;
  return out;
}

PnpResult EstimateTargetPose(const CameraIntrinsics& camera, const TargetModel& target,
                             const std::vector<TagCorners>& tags, const PnpOptions& options) {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector2d> pixels;
  std::set<int> used;
  int ignored = 0;
  for (const TagCorners& tc : tags) {
    const TargetTag* tag = target.FindTag(tc.tag_id);
    if (!tag || !used.insert(tc.tag_id).second) {
      ++ignored;
      continue;
    }
    const std::array<Eigen::Vector3d, 4> corners = target.TagCornersInRobot(*tag);
    for (size_t k = 0; k < 4; ++k) {
      points.push_back(corners[k]);
      pixels.push_back(tc.corners_px[k]);
    }
  }
  PnpResult r = SolvePnp(camera, points, pixels, options);
  r.num_tags = static_cast<int>(used.size());
  r.num_ignored_tags = ignored;
  if (used.empty() && !tags.empty() && !r.ok()) {
    r.message = "none of the " + std::to_string(tags.size()) + " tags belongs to the target";
  }
  return r;
}

}  // namespace sightline::apriltag
