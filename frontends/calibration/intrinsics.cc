#include "frontends/calibration/intrinsics.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "estimation/geometry/error.h"
#include "estimation/geometry/pose3.h"

namespace sightline::calibration {

namespace {

std::string Fixed(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// Parses a whole string as a positive integer / a positive finite number.
bool ParsePositiveInt(const std::string& s, int* out) {
  if (s.empty() || s.size() > 6) return false;
  for (char c : s)
    if (c < '0' || c > '9') return false;
  *out = std::atoi(s.c_str());
  return *out > 0;
}

bool ParsePositiveNumber(const std::string& s, double* out) {
  if (s.empty()) return false;
  char* end = nullptr;
  *out = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(*out) && *out > 0.0;
}

struct ViewPoints {
  std::vector<cv::Point3f> object;
  std::vector<cv::Point2f> image;
  // Tag targets: the tags as planar views in their own frames (for the
  // initial camera matrix).
  std::vector<std::vector<cv::Point3f>> tag_object;
  std::vector<std::vector<cv::Point2f>> tag_image;
};

bool FindChessboard(const cv::Mat& gray, const BoardSpec& board, const IntrinsicsOptions& options,
                    ViewPoints* view, std::string* reason) {
  std::vector<cv::Point2f> corners;
  const cv::Size pattern(board.cols, board.rows);
  if (!cv::findChessboardCorners(gray, pattern, corners,
                                 cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
    *reason = "chessboard " + std::to_string(board.cols) + "x" + std::to_string(board.rows) +
              " not found";
    return false;
  }
  const int w = options.subpix_half_window_px;
  cv::cornerSubPix(gray, corners, cv::Size(w, w), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT,
                                    options.subpix_max_iterations, options.subpix_epsilon_px));
  for (int r = 0; r < board.rows; ++r) {
    for (int c = 0; c < board.cols; ++c) {
      view->object.emplace_back(static_cast<float>(c * board.square_m),
                                static_cast<float>(r * board.square_m), 0.0f);
    }
  }
  view->image = corners;
  return true;
}

bool FindTagTarget(const cv::Mat& gray, const BoardSpec& board, const IntrinsicsOptions& options,
                   apriltag::TagDetector* detector, ViewPoints* view, std::string* reason) {
  int unknown = 0;
  for (const apriltag::TagDetection& d : detector->Detect(gray)) {
    const TargetTag* tag = board.target.FindTag(d.id);
    if (!tag) {
      ++unknown;
      continue;
    }
    const std::array<Eigen::Vector3d, 4> in_target = board.target.TagCornersInRobot(*tag);
    const std::array<Eigen::Vector3d, 4> in_tag = TargetModel::TagCornersInTag(tag->size_m);
    std::vector<cv::Point3f> tag_obj;
    std::vector<cv::Point2f> tag_img;
    for (size_t k = 0; k < 4; ++k) {
      const cv::Point2f px(static_cast<float>(d.corners_px[k].x()),
                           static_cast<float>(d.corners_px[k].y()));
      view->object.emplace_back(static_cast<float>(in_target[k].x()),
                                static_cast<float>(in_target[k].y()),
                                static_cast<float>(in_target[k].z()));
      view->image.push_back(px);
      tag_obj.emplace_back(static_cast<float>(in_tag[k].x()), static_cast<float>(in_tag[k].y()),
                           0.0f);
      tag_img.push_back(px);
    }
    view->tag_object.push_back(tag_obj);
    view->tag_image.push_back(tag_img);
  }
  if (static_cast<int>(view->object.size()) < options.min_tag_points_per_view) {
    *reason = "no tag of the target found" +
              (unknown > 0 ? " (" + std::to_string(unknown) + " other tags)" : std::string());
    return false;
  }
  return true;
}

bool IsPlanar(const std::vector<std::vector<cv::Point3f>>& views) {
  for (const auto& v : views)
    for (const cv::Point3f& p : v)
      if (std::abs(p.z) > 1e-9f) return false;
  return true;
}

}  // namespace

std::string BoardSpec::Describe() const {
  if (kind == Kind::kChessboard) {
    return "chessboard " + std::to_string(cols) + "x" + std::to_string(rows) + ", square " +
           Fixed(square_m) + " m";
  }
  return "tag target, " + target.family + ", " + std::to_string(target.tags.size()) + " tags";
}

bool BoardSpec::IsValid(std::string* why) const {
  auto fail = [&](const std::string& s) {
    if (why) *why = s;
    return false;
  };
  if (kind == Kind::kChessboard) {
    if (cols < 2 || rows < 2) return fail("a chessboard needs at least 2x2 inner corners");
    if (cols == rows)
      return fail("a square chessboard (" + std::to_string(cols) + "x" + std::to_string(rows) +
                  ") has no defined orientation; use one with COLS != ROWS");
    if (!(square_m > 0.0) || !std::isfinite(square_m)) return fail("the square size must be > 0");
    return true;
  }
  if (target.tags.empty()) return fail("the tag target has no tags");
  for (const TargetTag& t : target.tags)
    if (!(t.size_m > 0.0)) return fail("tag " + std::to_string(t.id) + " has no size");
  return true;
}

BoardSpec ParseChessboardSpec(const std::string& text) {
  const std::string expected =
      " (expected chessboard:COLSxROWS:SQUARE_M, e.g. chessboard:9x6:0.025)";
  const size_t c1 = text.find(':');
  const size_t c2 = c1 == std::string::npos ? c1 : text.find(':', c1 + 1);
  if (c1 == std::string::npos || c2 == std::string::npos || text.substr(0, c1) != "chessboard")
    throw InputError("bad board '" + text + "'" + expected);
  const std::string size = text.substr(c1 + 1, c2 - c1 - 1);
  const size_t x = size.find('x');
  BoardSpec b;
  b.kind = BoardSpec::Kind::kChessboard;
  if (x == std::string::npos || !ParsePositiveInt(size.substr(0, x), &b.cols) ||
      !ParsePositiveInt(size.substr(x + 1), &b.rows)) {
    throw InputError("bad board '" + text + "': '" + size + "' is not COLSxROWS inner corners" +
                     expected);
  }
  if (!ParsePositiveNumber(text.substr(c2 + 1), &b.square_m)) {
    throw InputError("bad board '" + text + "': '" + text.substr(c2 + 1) +
                     "' is not a positive square size in metres" + expected);
  }
  std::string why;
  if (!b.IsValid(&why)) throw InputError("bad board '" + text + "': " + why);
  return b;
}

BoardSpec TagTargetBoard(const TargetModel& target) {
  BoardSpec b;
  b.kind = BoardSpec::Kind::kTagTarget;
  b.target = target;
  return b;
}

bool IntrinsicsOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& s) {
    if (why) *why = s;
    return false;
  };
  if (subpix_half_window_px < 1) return fail("subpix_half_window_px must be >= 1");
  if (subpix_max_iterations < 1) return fail("subpix_max_iterations must be >= 1");
  if (!(subpix_epsilon_px > 0.0)) return fail("subpix_epsilon_px must be > 0");
  if (min_tag_points_per_view < 4) return fail("min_tag_points_per_view must be >= 4");
  return detector.IsValid(why);
}

IntrinsicsResult CalibrateIntrinsics(const std::vector<CalibrationImage>& images,
                                     const BoardSpec& board, const IntrinsicsOptions& options) {
  std::string why;
  if (!board.IsValid(&why)) throw InputError("board: " + why);
  if (!options.IsValid(&why)) throw InputError("calibration options: " + why);
  std::unique_ptr<apriltag::TagDetector> detector;
  if (board.kind == BoardSpec::Kind::kTagTarget) {
    apriltag::DetectorOptions d = options.detector;
    d.family = board.target.family;
    detector = std::make_unique<apriltag::TagDetector>(d);
  }

  IntrinsicsResult result;
  std::vector<std::vector<cv::Point3f>> object_points;
  std::vector<std::vector<cv::Point2f>> image_points;
  std::vector<std::vector<cv::Point3f>> tag_object;
  std::vector<std::vector<cv::Point2f>> tag_image;
  std::vector<size_t> used_index;  // into result.views
  cv::Size image_size;
  for (const CalibrationImage& in : images) {
    ViewReport report;
    report.name = in.name;
    ViewPoints view;
    if (in.image.empty()) {
      report.reason = "cannot read the image";
    } else if (!image_size.empty() && in.image.size() != image_size) {
      report.reason = "size " + std::to_string(in.image.cols) + "x" +
                      std::to_string(in.image.rows) + " differs from the first view's " +
                      std::to_string(image_size.width) + "x" + std::to_string(image_size.height);
    } else {
      const cv::Mat gray = apriltag::ToGray8(in.image);
      const bool found =
          board.kind == BoardSpec::Kind::kChessboard
              ? FindChessboard(gray, board, options, &view, &report.reason)
              : FindTagTarget(gray, board, options, detector.get(), &view, &report.reason);
      if (found) {
        if (image_size.empty()) image_size = in.image.size();
        report.used = true;
        report.points = static_cast<int>(view.object.size());
        object_points.push_back(view.object);
        image_points.push_back(view.image);
        tag_object.insert(tag_object.end(), view.tag_object.begin(), view.tag_object.end());
        tag_image.insert(tag_image.end(), view.tag_image.begin(), view.tag_image.end());
        used_index.push_back(result.views.size());
      }
    }
    if (report.used) {
      ++result.views_used;
      result.points += report.points;
    } else {
      ++result.views_rejected;
    }
    result.views.push_back(report);
  }
  if (object_points.empty()) {
    throw InputError("no usable view: the board (" + board.Describe() +
                     ") was found in none of the " + std::to_string(images.size()) + " images");
  }

  cv::Mat k = cv::Mat::eye(3, 3, CV_64F);
  cv::Mat dist = cv::Mat::zeros(5, 1, CV_64F);
  int flags = options.calibration_flags;
  if (options.fix_k3) flags |= cv::CALIB_FIX_K3;
  if (!IsPlanar(object_points)) {
    // Zhang's closed form needs a planar board; start from the tags.
    k = cv::initCameraMatrix2D(tag_object, tag_image, image_size, 1.0);
    flags |= cv::CALIB_USE_INTRINSIC_GUESS;
  }
  std::vector<cv::Mat> rvecs, tvecs;
  try {
    result.rms_px =
        cv::calibrateCamera(object_points, image_points, image_size, k, dist, rvecs, tvecs, flags);
  } catch (const cv::Exception& e) {
    throw InputError("calibration failed on " + std::to_string(object_points.size()) +
                     " views: " + e.what());
  }
  CameraIntrinsics& cam = result.camera;
  cam.width = image_size.width;
  cam.height = image_size.height;
  cam.fx = k.at<double>(0, 0);
  cam.fy = k.at<double>(1, 1);
  cam.cx = k.at<double>(0, 2);
  cam.cy = k.at<double>(1, 2);
  for (int i = 0; i < 5; ++i) cam.distortion[static_cast<size_t>(i)] = dist.at<double>(i);

  for (size_t v = 0; v < object_points.size(); ++v) {
    std::vector<cv::Point2f> projected;
    cv::projectPoints(object_points[v], rvecs[v], tvecs[v], k, dist, projected);
    double sum = 0;
    for (size_t i = 0; i < projected.size(); ++i) {
      const cv::Point2f d = projected[i] - image_points[v][i];
      sum += d.dot(d);
    }
    result.views[used_index[v]].rms_px = std::sqrt(sum / static_cast<double>(projected.size()));
  }
  return result;
}

IntrinsicsResult CalibrateIntrinsicsFromFiles(const std::vector<std::string>& paths,
                                              const BoardSpec& board,
                                              const IntrinsicsOptions& options) {
  std::vector<CalibrationImage> images;
  for (const std::string& p : paths) {
    // A missing file is a skipped view; checked first to keep OpenCV's own
    // warning off stderr.
    std::error_code ec;
    const bool exists = std::filesystem::is_regular_file(p, ec);
    images.push_back({p, exists ? cv::imread(p, cv::IMREAD_GRAYSCALE) : cv::Mat()});
  }
  return CalibrateIntrinsics(images, board, options);
}

IntrinsicsResult CalibrateIntrinsicsFromPosedViews(const std::vector<PosedTargetView>& views,
                                                   const TargetModel& target, int width, int height,
                                                   const CameraIntrinsics& initial, bool fix_k3,
                                                   int min_points) {
  std::vector<cv::Point3f> object;
  std::vector<cv::Point2f> image;
  IntrinsicsResult result;
  // Coordinates relative to the first robot pose keep the float object
  // points precise.
  const Pose2 origin = views.empty() ? Pose2() : views.front().pose_robot;
  for (const PosedTargetView& v : views) {
    ViewReport report;
    const Pose3 pose = Pose3FromPose2(Between(origin, v.pose_robot));
    for (const auto& [id, corners] : v.tags) {
      const TargetTag* tag = target.FindTag(id);
      if (tag == nullptr) continue;
      const std::array<Eigen::Vector3d, 4> robot = target.TagCornersInRobot(*tag);
      for (int c = 0; c < 4; ++c) {
        const Eigen::Vector3d p = pose * robot[static_cast<size_t>(c)];
        object.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()),
                            static_cast<float>(p.z()));
        image.emplace_back(static_cast<float>(corners[static_cast<size_t>(c)].x()),
                           static_cast<float>(corners[static_cast<size_t>(c)].y()));
        ++report.points;
      }
    }
    report.used = report.points > 0;
    if (!report.used) report.reason = "no tag of the target";
    (report.used ? result.views_used : result.views_rejected) += 1;
    result.views.push_back(report);
  }
  if (static_cast<int>(object.size()) < min_points) {
    throw InputError("calibration from posed views needs at least " + std::to_string(min_points) +
                     " corners, got " + std::to_string(object.size()));
  }
  // Several starts: 'initial' and focal lengths from 0.5 to 2 image widths
  // (fields of view of 90 to 28 degrees) with the principal point at the
  // centre; the fit with the lowest RMS wins. One start from a poor guess
  // can end in a local minimum (measured: focal lengths off by 5x).
  std::vector<CameraIntrinsics> starts{initial};
  for (const double f : {0.5, 0.8, 1.2, 2.0}) {
    CameraIntrinsics k = initial;
    k.fx = k.fy = f * width;
    k.cx = 0.5 * width - 0.5;
    k.cy = 0.5 * height - 0.5;
    k.distortion = {};
    starts.push_back(k);
  }
  result.points = static_cast<int>(object.size());
  bool found = false;
  std::string failure;
  for (const CameraIntrinsics& start : starts) {
    if (!(start.fx > 0) || !(start.fy > 0)) continue;
    cv::Mat k = (cv::Mat_<double>(3, 3) << start.fx, 0, start.cx, 0, start.fy, start.cy, 0, 0, 1);
    cv::Mat dist = cv::Mat::zeros(5, 1, CV_64F);
    int flags = cv::CALIB_USE_INTRINSIC_GUESS;
    if (fix_k3) flags |= cv::CALIB_FIX_K3;
    std::vector<cv::Mat> rvecs, tvecs;
    double rms = 0.0;
    try {
      rms = cv::calibrateCamera(std::vector<std::vector<cv::Point3f>>{object},
                                std::vector<std::vector<cv::Point2f>>{image},
                                cv::Size(width, height), k, dist, rvecs, tvecs, flags);
    } catch (const cv::Exception& e) {
      failure = e.what();
      continue;
    }
    CameraIntrinsics cam;
    cam.width = width;
    cam.height = height;
    cam.fx = k.at<double>(0, 0);
    cam.fy = k.at<double>(1, 1);
    cam.cx = k.at<double>(0, 2);
    cam.cy = k.at<double>(1, 2);
    for (int i = 0; i < 5; ++i) cam.distortion[static_cast<size_t>(i)] = dist.at<double>(i);
    if (!cam.IsValid() || !std::isfinite(rms)) continue;
    if (!found || rms < result.rms_px) {
      result.camera = cam;
      result.rms_px = rms;
      found = true;
    }
  }
  if (!found) {
    throw InputError("calibration from " + std::to_string(views.size()) + " posed views failed" +
                     (failure.empty() ? "" : ": " + failure));
  }
  return result;
}

}  // namespace sightline::calibration
