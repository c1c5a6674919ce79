// AprilTag detection: a thin owner of libapriltag's detector (Wang & Olson,
// "AprilTag 2: Efficient and robust fiducial detection", IROS 2016; the
// AprilTag 3 code of the Debian libapriltag package).
//
// Pixel convention. Corners and centres are returned in OpenCV's convention,
// the one camera_model.h and cv::calibrateCamera use: pixel (i, j) has its
// centre at (i, j). libapriltag puts pixel centres at (i + 0.5, j + 0.5)
// (compute_lfps in apriltag_quad_thresh.c adds 0.5 when it converts its
// half-pixel edge points), so every coordinate it returns is shifted by
// -0.5 here. Add 0.5 to compare with the upstream reference files.
//
// Corner order is AprilTag's (apriltag_detection_t::p): corner k images the
// tag-frame point (-s/2, s/2), (s/2, s/2), (s/2, -s/2), (-s/2, -s/2) for k =
// 0..3 (TargetModel::TagCornersInTag), i.e. bottom-left, bottom-right,
// top-right, top-left of the upright tag, counter-clockwise as seen in an
// image with y down.
#ifndef SIGHTLINE_FRONTENDS_APRILTAG_DETECTOR_H_
#define SIGHTLINE_FRONTENDS_APRILTAG_DETECTOR_H_

#include <Eigen/Core>
#include <array>
#include <memory>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

namespace sightline::apriltag {

struct DetectorOptions {
  // Any family of SupportedFamilies().
  std::string family = "tag36h11";
  // apriltag_detector_t::quad_decimate. 1 finds small tags and gives the most
  // accurate corners; libapriltag's own default of 2 is about 3x faster but
  // misses 25-30% of the tags in data/apriltag/ and moves corners by up to
  // 1.9 px there (data/apriltag/README.md).
  double decimate = 1.0;
  // apriltag_detector_t::quad_sigma: Gaussian blur (px) of the image used
  // for quad detection; 0.8 helps very noisy images.
  double sigma = 0.0;
  // apriltag_detector_t::refine_edges: snap the quad edges to the image
  // gradient. Meant for decimate > 1; libapriltag 3.3 applies it at
  // decimate 1 too (despite its header), where it moves corners on
  // data/apriltag/ by up to 0.7 px off the reference and loses a tag, so it
  // is off by default. Turn it on together with decimation.
  bool refine_edges = false;
  int threads = 1;
  // apriltag_detector_t::decode_sharpening (libapriltag's default).
  double decode_sharpening = 0.25;
  // Bits the decoder may correct (apriltag_detector_add_family_bits; 2 is
  // libapriltag's default, larger values cost much memory).
  int max_bits_corrected = 2;

  // False with the reason for an unusable option (unknown family, decimate
  // < 1, negative sigma, threads < 1, bits outside 0..3).
  bool IsValid(std::string* why) const;
};

struct TagDetection {
  std::string family;
  int id = -1;
  int hamming = 0;               // bits corrected
  double decision_margin = 0.0;  // mean |bit intensity - threshold|
  std::array<Eigen::Vector2d, 4> corners_px;
  Eigen::Vector2d center_px = Eigen::Vector2d::Zero();
};

// The families libapriltag 3.3 ships, by their upstream names.
const std::vector<std::string>& SupportedFamilies();

// Converts an 8-bit or 16-bit image with 1, 3 (BGR) or 4 (BGRA) channels to
// the 8-bit grayscale image the detector works on. Throws InputError for
// other types or an empty image.
cv::Mat ToGray8(const cv::Mat& image);

class TagDetector {
 public:
  // Throws InputError when the options are invalid (unknown family ...).
  explicit TagDetector(const DetectorOptions& options);
  ~TagDetector();
  TagDetector(const TagDetector&) = delete;
  TagDetector& operator=(const TagDetector&) = delete;

  // Detections sorted by id, then by centre (x, then y). Not thread-safe:
  // one detector per thread (libapriltag's detector keeps per-frame state).
  std::vector<TagDetection> Detect(const cv::Mat& image);
  // Reads 'path' as grayscale (libjpeg's luma, the closest to libapriltag's
  // own decoder); throws InputError(path, 0, ...) when it cannot be read.
  std::vector<TagDetection> DetectFile(const std::string& path);

  const DetectorOptions& options() const { return options_; }

 private:
  struct Impl;
  DetectorOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sightline::apriltag

#endif  // SIGHTLINE_FRONTENDS_APRILTAG_DETECTOR_H_
