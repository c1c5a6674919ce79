// sightline detect: AprilTag detections in one image as JSON on stdout
// (frontends/apriltag/detector.h), a one-line summary on stderr.
#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "estimation/geometry/error.h"
#include "frontends/apriltag/detector.h"
#include "tools/sightline/command.h"

namespace sightline::cli {

namespace {

struct DetectArgs {
  std::string image;
  apriltag::DetectorOptions options;
};

nlohmann::json Point(const Eigen::Vector2d& p) { return {p.x(), p.y()}; }

int RunDetect(const DetectArgs& args) {
  std::string why;
  if (!args.options.IsValid(&why)) throw InputError(why);
  apriltag::TagDetector detector(args.options);
  // Grayscale decoding by libjpeg/libpng, as TagDetector::DetectFile does.
  std::error_code ec;
  const cv::Mat image = std::filesystem::is_regular_file(args.image, ec)
                            ? cv::imread(args.image, cv::IMREAD_GRAYSCALE)
                            : cv::Mat();
  if (image.empty()) {
    throw InputError(args.image, 0, "cannot read the image (missing file or not an image)");
  }
  const auto start = std::chrono::steady_clock::now();
  const std::vector<apriltag::TagDetection> found = detector.Detect(image);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  nlohmann::json detections = nlohmann::json::array();
  for (const apriltag::TagDetection& d : found) {
    nlohmann::json corners = nlohmann::json::array();
    for (const Eigen::Vector2d& c : d.corners_px) corners.push_back(Point(c));
    detections.push_back({{"id", d.id},
                          {"hamming", d.hamming},
                          {"decision_margin", d.decision_margin},
                          {"center", Point(d.center_px)},
                          {"corners", corners}});
  }
  const apriltag::DetectorOptions& o = args.options;
  const nlohmann::json j{
      {"image", args.image},
      {"width", image.cols},
      {"height", image.rows},
      {"family", o.family},
      {"options",
       {{"decimate", o.decimate},
        {"sigma", o.sigma},
        {"refine_edges", o.refine_edges},
        {"threads", o.threads},
        {"max_bits_corrected", o.max_bits_corrected}}},
      {"pixel_convention", "pixel centres at integer coordinates (OpenCV); libapriltag's p - 0.5"},
      {"corner_order", "AprilTag: tag-frame (-s/2,s/2), (s/2,s/2), (s/2,-s/2), (-s/2,-s/2)"},
      {"count", found.size()},
      {"time_s", seconds},
      {"detections", detections},
  };
  std::cout << j.dump(2) << "\n";
  std::cerr << found.size() << " " << o.family << " tags in " << args.image << " (" << image.cols
            << "x" << image.rows << ", " << static_cast<int>(seconds * 1e3 + 0.5) << " ms)\n";
  return kExitOk;
}

}  // namespace

void AddDetectCommand(CLI::App* app, CommandRunner* selected) {
  auto args = std::make_shared<DetectArgs>();
  CLI::App* sub = AddCommand(app, "detect", "detect AprilTags in an image, print JSON", selected,
                             [args]() { return RunDetect(*args); });
  apriltag::DetectorOptions& o = args->options;
  sub->add_option("--image", args->image, "image file (any format OpenCV reads)")->required();
  std::string families;
  for (const std::string& f : apriltag::SupportedFamilies())
    families += (families.empty() ? "" : ", ") + f;
  sub->add_option("--family", o.family, "tag family: " + families)->capture_default_str();
  sub->add_option("--decimate", o.decimate,
                  "quad detection on an image decimated by this factor (faster, less accurate)")
      ->capture_default_str();
  sub->add_option("--sigma", o.sigma,
                  "Gaussian blur (px) before quad detection; 0.8 for noisy images")
      ->capture_default_str();
  sub->add_flag("--refine-edges,!--no-refine-edges", o.refine_edges,
                "snap quad edges to the image gradient (recommended with --decimate > 1)");
  sub->add_option("--threads", o.threads, "detector threads")->capture_default_str();
  sub->add_option("--max-bits", o.max_bits_corrected,
                  "bit errors the decoder corrects (0..3; large families need much memory at 2+)")
      ->capture_default_str();
}

}  // namespace sightline::cli
