#include "frontends/apriltag/detector.h"

extern "C" {
#include <apriltag.h>
#include <tag16h5.h>
#include <tag25h9.h>
#include <tag36h10.h>
#include <tag36h11.h>
#include <tagCircle21h7.h>
#include <tagCircle49h12.h>
#include <tagCustom48h12.h>
#include <tagStandard41h12.h>
#include <tagStandard52h13.h>
}

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "estimation/geometry/error.h"

namespace sightline::apriltag {

namespace {

struct FamilyFunctions {
  const char* name;
  apriltag_family_t* (*create)();
  void (*destroy)(apriltag_family_t*);
};

const std::vector<FamilyFunctions>& Families() {
  static const std::vector<FamilyFunctions> families = {
      {"tag36h11", tag36h11_create, tag36h11_destroy},
      {"tag36h10", tag36h10_create, tag36h10_destroy},
      {"tag25h9", tag25h9_create, tag25h9_destroy},
      {"tag16h5", tag16h5_create, tag16h5_destroy},
      {"tagCircle21h7", tagCircle21h7_create, tagCircle21h7_destroy},
      {"tagCircle49h12", tagCircle49h12_create, tagCircle49h12_destroy},
      {"tagCustom48h12", tagCustom48h12_create, tagCustom48h12_destroy},
      {"tagStandard41h12", tagStandard41h12_create, tagStandard41h12_destroy},
      {"tagStandard52h13", tagStandard52h13_create, tagStandard52h13_destroy},
  };
  return families;
}

const FamilyFunctions* FindFamily(const std::string& name) {
  for (const FamilyFunctions& f : Families())
    if (name == f.name) return &f;
  return nullptr;
}

// libapriltag's pixel centres are at +0.5 (see detector.h).
constexpr double kApriltagToOpenCvPx = -0.5;

}  // namespace

const std::vector<std::string>& SupportedFamilies() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const FamilyFunctions& f : Families()) out.push_back(f.name);
    return out;
  }();
  return names;
}

bool DetectorOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& s) {
    if (why) *why = s;
    return false;
  };
  if (!FindFamily(family)) {
    std::string list;
    for (const std::string& f : SupportedFamilies()) list += (list.empty() ? "" : ", ") + f;
    return fail("unknown tag family '" + family + "' (known: " + list + ")");
  }
  if (!(decimate >= 1.0) || !std::isfinite(decimate))
    return fail("decimate must be a number >= 1, got " + std::to_string(decimate));
  if (!(sigma >= 0.0) || !std::isfinite(sigma))
    return fail("sigma must be >= 0 px, got " + std::to_string(sigma));
  if (threads < 1) return fail("threads must be >= 1, got " + std::to_string(threads));
  if (!(decode_sharpening >= 0.0) || !std::isfinite(decode_sharpening))
    return fail("decode_sharpening must be >= 0");
  if (max_bits_corrected < 0 || max_bits_corrected > 3)
    return fail("max_bits_corrected must be in 0..3, got " + std::to_string(max_bits_corrected));
  return true;
}

cv::Mat ToGray8(const cv::Mat& image) {
  if (image.empty()) throw InputError("empty image");
  cv::Mat depth8;
  if (image.depth() == CV_8U) {
    depth8 = image;
  } else if (image.depth() == CV_16U) {
    image.convertTo(depth8, CV_8U, 1.0 / 257.0);
  } else {
    throw InputError("unsupported image depth (expected 8 or 16 bit)");
  }
  cv::Mat gray;
  switch (depth8.channels()) {
    case 1:
      gray = depth8;
      break;
    case 3:
      cv::cvtColor(depth8, gray, cv::COLOR_BGR2GRAY);
      break;
    case 4:
      cv::cvtColor(depth8, gray, cv::COLOR_BGRA2GRAY);
      break;
    default:
      throw InputError("unsupported image with " + std::to_string(depth8.channels()) +
                       " channels (expected 1, 3 or 4)");
  }
  return gray;
}

struct TagDetector::Impl {
  const FamilyFunctions* functions = nullptr;
  apriltag_family_t* family = nullptr;
  apriltag_detector_t* detector = nullptr;
  ~Impl() {
    if (detector) apriltag_detector_destroy(detector);
    if (family) functions->destroy(family);
  }
};

TagDetector::TagDetector(const DetectorOptions& options)
    : options_(options), impl_(std::make_unique<Impl>()) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(why);
  impl_->functions = FindFamily(options.family);
  impl_->family = impl_->functions->create();
  impl_->detector = apriltag_detector_create();
  apriltag_detector_add_family_bits(impl_->detector, impl_->family, options.max_bits_corrected);
  impl_->detector->quad_decimate = static_cast<float>(options.decimate);
  impl_->detector->quad_sigma = static_cast<float>(options.sigma);
  impl_->detector->refine_edges = options.refine_edges;
  impl_->detector->nthreads = options.threads;
  impl_->detector->decode_sharpening = options.decode_sharpening;
}

TagDetector::~TagDetector() = default;

std::vector<TagDetection> TagDetector::Detect(const cv::Mat& image) {
  // A private contiguous copy: libapriltag takes a non-const image.
  cv::Mat gray = ToGray8(image).clone();
  image_u8_t im{gray.cols, gray.rows, static_cast<int32_t>(gray.step[0]), gray.data};
  zarray_t* found = apriltag_detector_detect(impl_->detector, &im);
  std::vector<TagDetection> out;
  out.reserve(static_cast<size_t>(zarray_size(found)));
  for (int i = 0; i < zarray_size(found); ++i) {
    apriltag_detection_t* det = nullptr;
    zarray_get(found, i, &det);
    TagDetection d;
    d.family = options_.family;
    d.id = det->id;
    d.hamming = det->hamming;
    d.decision_margin = det->decision_margin;
    for (int k = 0; k < 4; ++k) {
      d.corners_px[static_cast<size_t>(k)] =
          Eigen::Vector2d(det->p[k][0], det->p[k][1]).array() + kApriltagToOpenCvPx;
    }
    d.center_px = Eigen::Vector2d(det->c[0], det->c[1]).array() + kApriltagToOpenCvPx;
    out.push_back(d);
  }
  apriltag_detections_destroy(found);
  std::sort(out.begin(), out.end(), [](const TagDetection& a, const TagDetection& b) {
    if (a.id != b.id) return a.id < b.id;
    if (a.center_px.x() != b.center_px.x()) return a.center_px.x() < b.center_px.x();
    return a.center_px.y() < b.center_px.y();
  });
  return out;
}

std::vector<TagDetection> TagDetector::DetectFile(const std::string& path) {
  // Checked first to keep OpenCV's own warning about missing files off stderr.
  std::error_code ec;
  const cv::Mat image = std::filesystem::is_regular_file(path, ec)
                            ? cv::imread(path, cv::IMREAD_GRAYSCALE)
                            : cv::Mat();
  if (image.empty())
    throw InputError(path, 0, "cannot read the image (missing file or not an image)");
  return Detect(image);
}

}  // namespace sightline::apriltag
