#include "frontends/sim/render.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <regex>
#include <vector>

#include "estimation/geometry/error.h"

namespace sightline::sim {

namespace {

// One tag facing the camera, prepared for ray casting.
struct TagPlane {
  Eigen::Matrix3d r_tag_camera;
  Eigen::Vector3d camera_in_tag;  // camera centre in the tag frame (z < 0)
  double cells_per_m = 0;         // bitmap cells per metre
  double half_cells = 0;          // half the bitmap width, cells
  const cv::Mat* bitmap = nullptr;
  cv::Rect box;  // pixels the tag may cover
};

// Distortion (camera_model.h) of undistorted normalized coordinates and its
// Jacobian d(distorted)/d(undistorted).
Eigen::Vector2d Distort(const CameraIntrinsics& k, const Eigen::Vector2d& p, Eigen::Matrix2d* j) {
  const double k1 = k.distortion[0], k2 = k.distortion[1], p1 = k.distortion[2],
               p2 = k.distortion[3], k3 = k.distortion[4];
  const double x = p.x(), y = p.y(), r2 = x * x + y * y;
  const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double d_radial = k1 + r2 * (2 * k2 + 3 * k3 * r2);  // d radial / d r2
  (*j)(0, 0) = radial + 2 * x * x * d_radial + 2 * p1 * y + 6 * p2 * x;
  (*j)(0, 1) = 2 * x * y * d_radial + 2 * p1 * x + 2 * p2 * y;
  (*j)(1, 0) = 2 * x * y * d_radial + 2 * p1 * x + 2 * p2 * y;
  (*j)(1, 1) = radial + 2 * y * y * d_radial + 6 * p1 * y + 2 * p2 * x;
  return {x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x),
          y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y};
}

// Pixel box that the tag's bitmap (white margin included) can cover: its
// outline sampled densely (edges bend under distortion), plus a margin for
// the blur.
cv::Rect TagBox(const CameraIntrinsics& k, const Pose3& pose_camera_tag, double half_m,
                double margin_px) {
  const cv::Rect image(0, 0, k.width, k.height);
  constexpr int kPerEdge = 32;
  double u0 = INFINITY, v0 = INFINITY, u1 = -INFINITY, v1 = -INFINITY;
  const Eigen::Vector2d corners[4] = {
      {-half_m, -half_m}, {half_m, -half_m}, {half_m, half_m}, {-half_m, half_m}};
  for (int e = 0; e < 4; ++e) {
    for (int s = 0; s < kPerEdge; ++s) {
      const Eigen::Vector2d q =
          corners[e] + (corners[(e + 1) % 4] - corners[e]) * (static_cast<double>(s) / kPerEdge);
      const Eigen::Vector3d pc = pose_camera_tag * Eigen::Vector3d(q.x(), q.y(), 0.0);
      Eigen::Vector2d uv;
      // Part of the tag behind the camera: its image is unbounded.
      if (!Project(k, pc, &uv)) return image;
      u0 = std::min(u0, uv.x());
      v0 = std::min(v0, uv.y());
      u1 = std::max(u1, uv.x());
      v1 = std::max(v1, uv.y());
    }
  }
  const double lo_u = std::max(u0 - margin_px, -1.0), lo_v = std::max(v0 - margin_px, -1.0);
  const double hi_u = std::min(u1 + margin_px, k.width + 1.0),
               hi_v = std::min(v1 + margin_px, k.height + 1.0);
  if (!(lo_u < hi_u) || !(lo_v < hi_v)) return cv::Rect();
  const cv::Rect box(
      cv::Point(static_cast<int>(std::floor(lo_u)), static_cast<int>(std::floor(lo_v))),
      cv::Point(static_cast<int>(std::ceil(hi_u)) + 1, static_cast<int>(std::ceil(hi_v)) + 1));
  return box & image;
}

}  // namespace

TagBitmaps::TagBitmaps(int total_width, int width_at_border)
    : total_width_(total_width), width_at_border_(width_at_border) {}

TagBitmaps TagBitmaps::LoadTag36h11(const std::string& dir) {
  TagBitmaps out(10, 8);
  const std::regex name("tag36_11_([0-9]{5})\\.png");
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    std::smatch m;
    const std::string file = entry.path().filename().string();
    if (!std::regex_match(file, m, name)) continue;
    const cv::Mat rgba = cv::imread(entry.path().string(), cv::IMREAD_UNCHANGED);
    if (rgba.empty()) throw InputError(entry.path().string(), 0, "cannot read the tag bitmap");
    cv::Mat gray;
    if (rgba.channels() == 4) {
      cv::cvtColor(rgba, gray, cv::COLOR_BGRA2GRAY);
    } else if (rgba.channels() == 3) {
      cv::cvtColor(rgba, gray, cv::COLOR_BGR2GRAY);
    } else {
      gray = rgba;
    }
    if (gray.rows != 10 || gray.cols != 10 || gray.depth() != CV_8U) {
      throw InputError(entry.path().string(), 0,
                       "a tag36h11 bitmap must be 10x10 8-bit (one pixel per cell)");
    }
    out.Add(std::stoi(m[1].str()), gray);
  }
  if (ec) throw InputError(dir, 0, "cannot list the tag bitmap folder: " + ec.message());
  if (out.size() == 0) throw InputError(dir, 0, "no tag36_11_NNNNN.png bitmaps in the folder");
  return out;
}

void TagBitmaps::Add(int id, const cv::Mat& bitmap) {
  if (bitmap.rows != total_width_ || bitmap.cols != total_width_ || bitmap.type() != CV_8UC1) {
    throw InputError("tag " + std::to_string(id) + ": bitmap must be " +
                     std::to_string(total_width_) + "x" + std::to_string(total_width_) +
                     " 8-bit gray");
  }
  bitmaps_[id] = bitmap.clone();
}

const cv::Mat* TagBitmaps::Find(int id) const {
  const auto it = bitmaps_.find(id);
  return it == bitmaps_.end() ? nullptr : &it->second;
}

bool RenderOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& s) {
    if (why) *why = s;
    return false;
  };
  if (supersampling < 1 || supersampling > 16) return fail("supersampling must be in 1..16");
  if (!(blur_sigma_px >= 0.0) || !std::isfinite(blur_sigma_px))
    return fail("blur_sigma_px must be >= 0");
  if (!(noise_stddev >= 0.0) || !std::isfinite(noise_stddev))
    return fail("noise_stddev must be >= 0");
  for (double level : {background, black, white}) {
    if (!(level >= 0.0 && level <= 255.0)) return fail("gray levels must be in [0, 255]");
  }
  return true;
}

bool UnprojectRadTan(const CameraIntrinsics& camera, const Eigen::Vector2d& uv, Eigen::Vector2d* xy,
                     Eigen::Matrix2d* d_xy_d_uv) {
  const Eigen::Vector2d m((uv.x() - camera.cx) / camera.fx, (uv.y() - camera.cy) / camera.fy);
  Eigen::Vector2d p = m;
  Eigen::Matrix2d j;
  bool converged = false;
  for (int it = 0; it < 30; ++it) {
    const Eigen::Vector2d r = Distort(camera, p, &j) - m;
    if (r.squaredNorm() < 1e-26) {
      converged = true;
      break;
    }
    const double det = j.determinant();
    if (!(std::abs(det) > 1e-12)) return false;
    p -= j.inverse() * r;
    if (!p.allFinite() || p.squaredNorm() > 1e6) return false;
  }
  if (!converged) return false;
  *xy = p;
  if (d_xy_d_uv) {
    Distort(camera, p, &j);
    // d(xy)/d(uv) = J^-1 diag(1/fx, 1/fy)
    *d_xy_d_uv = j.inverse() * Eigen::Vector2d(1.0 / camera.fx, 1.0 / camera.fy).asDiagonal();
  }
  return true;
}

cv::Mat RenderTargetView(const CameraIntrinsics& camera, const Pose3& pose_camera_target,
                         const TargetModel& target, const TagBitmaps& bitmaps,
                         const RenderOptions& options, Rng* rng, RenderReport* report) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("render options: " + why);
  if (!camera.IsValid()) throw InputError("render: invalid camera intrinsics");
  RenderReport local;
  const double blur_margin_px = 3.0 * options.blur_sigma_px + 2.0;

  std::vector<TagPlane> planes;
  for (const TargetTag& tag : target.tags) {
    const Pose3 pose_camera_tag = pose_camera_target * tag.pose_robot_tag;
    const Pose3 pose_tag_camera = pose_camera_tag.inverse();
    // The printed face looks along -z of the tag frame.
    if (!(pose_tag_camera.translation().z() < 0.0)) continue;
    const double half_m = 0.5 * tag.size_m * bitmaps.total_width() / bitmaps.width_at_border();
    const cv::Rect box = TagBox(camera, pose_camera_tag, half_m, blur_margin_px);
    if (box.empty()) continue;
    const cv::Mat* bitmap = bitmaps.Find(tag.id);
    if (!bitmap) {
      throw InputError("render: no bitmap for tag " + std::to_string(tag.id) + " of the target");
    }
    TagPlane p;
    p.r_tag_camera = pose_tag_camera.linear();
    p.camera_in_tag = pose_tag_camera.translation();
    p.cells_per_m = bitmaps.width_at_border() / tag.size_m;
    p.half_cells = 0.5 * bitmaps.total_width();
    p.bitmap = bitmap;
    p.box = box;
    planes.push_back(p);
    ++local.tags_drawn;
  }

  cv::Mat radiance(camera.height, camera.width, CV_32F, cv::Scalar(options.background));
  const int n = options.supersampling;
  const double inv_n2 = 1.0 / (n * n);
  const int total = bitmaps.total_width();
  std::vector<const TagPlane*> candidates;
  cv::Rect all;
  for (const TagPlane& p : planes) all |= p.box;
  for (int v = all.y; v < all.y + all.height; ++v) {
    float* row = radiance.ptr<float>(v);
    for (int u = all.x; u < all.x + all.width; ++u) {
      candidates.clear();
      for (const TagPlane& p : planes)
        if (p.box.contains(cv::Point(u, v))) candidates.push_back(&p);
      if (candidates.empty()) continue;
      // Undistort the pixel centre; the samples use the local linearization
      // (the second-order term over half a pixel is ~1e-6 px).
      Eigen::Vector2d xy0;
      Eigen::Matrix2d jac;
      if (!UnprojectRadTan(camera, Eigen::Vector2d(u, v), &xy0, &jac)) continue;
      double sum = 0.0;
      for (int sy = 0; sy < n; ++sy) {
        for (int sx = 0; sx < n; ++sx) {
          const Eigen::Vector2d offset((sx + 0.5) / n - 0.5, (sy + 0.5) / n - 0.5);
          const Eigen::Vector2d xy = xy0 + jac * offset;
          const Eigen::Vector3d ray(xy.x(), xy.y(), 1.0);
          double best_depth = INFINITY, value = options.background;
          for (const TagPlane* p : candidates) {
            const Eigen::Vector3d d = p->r_tag_camera * ray;
            if (!(d.z() > 0.0)) continue;  // parallel to or away from the plane
            const double lambda = -p->camera_in_tag.z() / d.z();
            if (!(lambda < best_depth)) continue;
            const Eigen::Vector3d hit = p->camera_in_tag + lambda * d;
            const double cx = hit.x() * p->cells_per_m + p->half_cells;
            const double cy = hit.y() * p->cells_per_m + p->half_cells;
            if (!(cx >= 0.0 && cy >= 0.0 && cx < total && cy < total)) continue;
            best_depth = lambda;
            const uint8_t cell = p->bitmap->at<uint8_t>(static_cast<int>(cy), static_cast<int>(cx));
            value = cell >= 128 ? options.white : options.black;
          }
          sum += value;
        }
      }
      row[u] = static_cast<float>(sum * inv_n2);
    }
  }

  if (options.blur_sigma_px > 0.0) {
    cv::GaussianBlur(radiance, radiance, cv::Size(0, 0), options.blur_sigma_px,
                     options.blur_sigma_px, cv::BORDER_REPLICATE);
  }
  cv::Mat out(camera.height, camera.width, CV_8UC1);
  for (int v = 0; v < camera.height; ++v) {
    const float* in = radiance.ptr<float>(v);
    uint8_t* o = out.ptr<uint8_t>(v);
    for (int u = 0; u < camera.width; ++u) {
      double g = in[u];
      if (rng && options.noise_stddev > 0.0) g += rng->Gaussian(0.0, options.noise_stddev);
      o[u] = static_cast<uint8_t>(std::clamp(std::lround(g), 0L, 255L));
    }
  }
  if (report) *report = local;
  return out;
}

}  // namespace sightline::sim
