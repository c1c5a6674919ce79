// The detector on the upstream AprilTag test images (data/apriltag/README.md):
// every reference tag found, no other, corners within 0.25 px.
#include "frontends/apriltag/detector.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "tests/support/test_support.h"

namespace sightline::apriltag {
namespace {

using ::sightline::testing::DataPath;
using ::sightline::testing::ThrowsInputError;

struct Reference {
  int id;
  std::array<Eigen::Vector2d, 4> corners;  // libapriltag's convention (+0.5)
};

// "id, (x0 y0), (x1 y1), (x2 y2), (x3 y3)" per line.
std::vector<Reference> ReadReference(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  std::vector<Reference> out;
  for (std::string line; std::getline(in, line);) {
    if (line.empty()) continue;
    Reference r;
    double v[8];
    const int n = std::sscanf(line.c_str(), "%d, (%lf %lf), (%lf %lf), (%lf %lf), (%lf %lf)", &r.id,
                              &v[0], &v[1], &v[2], &v[3], &v[4], &v[5], &v[6], &v[7]);
    EXPECT_EQ(n, 9) << path << ": " << line;
    for (int k = 0; k < 4; ++k) r.corners[static_cast<size_t>(k)] = {v[2 * k], v[2 * k + 1]};
    out.push_back(r);
  }
  return out;
}

double MaxCornerError(const Reference& ref, const TagDetection& d) {
  double e = 0;
  for (size_t k = 0; k < 4; ++k) {
    // Back to libapriltag's pixel convention (detector.h).
    const Eigen::Vector2d ours = d.corners_px[k] + Eigen::Vector2d(0.5, 0.5);
    e = std::max(e, (ours - ref.corners[k]).norm());
  }
  return e;
}

DetectorOptions UpstreamTestOptions() {
  DetectorOptions o;  // upstream test/test_detection.c
  o.decimate = 1.0;
  o.refine_edges = false;
  return o;
}

const char* kImages[] = {"33369213973_9d9bb4cc96_c", "34085369442_304b6bafd9_c"};

void CheckImage(const std::string& stem, const DetectorOptions& options, double tolerance_px,
                double* max_err, double* sum_err, int* count) {
  TagDetector detector(options);
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<TagDetection> found =
      detector.DetectFile(DataPath("apriltag/" + stem + ".jpg"));
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const std::vector<Reference> refs = ReadReference(DataPath("apriltag/" + stem + ".txt"));
  ASSERT_FALSE(refs.empty());
  // The same number: no tag missed, no false detection.
  EXPECT_EQ(found.size(), refs.size()) << stem;
  std::vector<bool> taken(found.size(), false);
  for (const Reference& ref : refs) {
    int best = -1;
    double best_err = INFINITY;
    for (size_t i = 0; i < found.size(); ++i) {
      if (taken[i] || found[i].id != ref.id) continue;
      const double e = MaxCornerError(ref, found[i]);
      if (e < best_err) {
        best_err = e;
        best = static_cast<int>(i);
      }
    }
    ASSERT_GE(best, 0) << stem << ": reference tag " << ref.id << " at (" << ref.corners[0].x()
                       << ", " << ref.corners[0].y() << ") not detected";
    taken[static_cast<size_t>(best)] = true;
    EXPECT_LE(best_err, tolerance_px) << stem << " tag at " << ref.corners[0].transpose();
    const TagDetection& d = found[static_cast<size_t>(best)];
    EXPECT_EQ(d.family, "tag36h11");
    EXPECT_LE(d.hamming, 2);
    EXPECT_GT(d.decision_margin, 0.0);
    // The centre lies inside the quad, near the mean of the corners.
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& c : d.corners_px) mean += 0.25 * c;
    EXPECT_LT((d.center_px - mean).norm(), 3.0);
    *max_err = std::max(*max_err, best_err);
    for (size_t k = 0; k < 4; ++k) {
      *sum_err += (d.corners_px[k] + Eigen::Vector2d(0.5, 0.5) - ref.corners[k]).norm();
      ++*count;
    }
  }
  std::printf("%s: %zu/%zu tags, %.1f ms\n", stem.c_str(), found.size(), refs.size(), ms);
}

TEST(TagDetectorTest, FindsEveryReferenceTagWithCornersWithinQuarterPixel) {
  double max_err = 0, sum_err = 0;
  int count = 0;
  for (const char* stem : kImages)
    CheckImage(stem, UpstreamTestOptions(), 0.25, &max_err, &sum_err, &count);
  std::printf("corner error vs upstream reference: max %.4f px, mean %.4f px over %d corners\n",
              max_err, sum_err / count, count);
  EXPECT_EQ(count, 4 * (12 + 25));
}

TEST(TagDetectorTest, DefaultOptionsAreTheValidatedOnes) {
  const DetectorOptions o;
  EXPECT_EQ(o.family, "tag36h11");
  EXPECT_EQ(o.decimate, 1.0);
  EXPECT_FALSE(o.refine_edges);
  EXPECT_EQ(o.sigma, 0.0);
}

TEST(TagDetectorTest, ColourAndGrayInputsFindTheSameTags) {
  const std::string path = DataPath("apriltag/34085369442_304b6bafd9_c.jpg");
  const cv::Mat colour = cv::imread(path, cv::IMREAD_COLOR);
  ASSERT_EQ(colour.channels(), 3);
  TagDetector detector(UpstreamTestOptions());
  const auto from_colour = detector.Detect(colour);
  const auto from_file = detector.DetectFile(path);
  ASSERT_EQ(from_colour.size(), from_file.size());
  for (size_t i = 0; i < from_file.size(); ++i) {
    EXPECT_EQ(from_colour[i].id, from_file[i].id);
    EXPECT_LT((from_colour[i].center_px - from_file[i].center_px).norm(), 0.5);
  }
}

TEST(TagDetectorTest, OtherFamiliesFindNoTag36h11Tags) {
  // Every family name libapriltag ships is accepted; the small families
  // (whose decode tables build quickly) do not mistake these tag36h11 tags
  // for their own. tag16h5 (minimum distance 5) is left out: it is known
  // for false positives on real images.
  for (const std::string& family : SupportedFamilies()) {
    DetectorOptions o;
    o.family = family;
    EXPECT_TRUE(o.IsValid(nullptr)) << family;
  }
  for (const std::string family : {"tag25h9", "tagCircle21h7"}) {
    DetectorOptions o;
    o.family = family;
    TagDetector detector(o);
    const auto found = detector.DetectFile(DataPath("apriltag/33369213973_9d9bb4cc96_c.jpg"));
    EXPECT_TRUE(found.empty()) << family << ": " << found.size();
  }
}

TEST(TagDetectorTest, BadOptionsAndUnreadableImagesAreInputErrors) {
  DetectorOptions o;
  o.family = "tag99h1";
  EXPECT_TRUE(
      ThrowsInputError([&] { TagDetector d(o); }, {"unknown tag family 'tag99h1'", "tag36h11"}));
  o = DetectorOptions();
  o.decimate = 0.5;
  EXPECT_TRUE(ThrowsInputError([&] { TagDetector d(o); }, {"decimate"}));
  o = DetectorOptions();
  o.threads = 0;
  EXPECT_TRUE(ThrowsInputError([&] { TagDetector d(o); }, {"threads"}));
  TagDetector detector(DetectorOptions{});
  const std::string bad = ::sightline::testing::WriteScratchFile("not_an_image.jpg", "hello\n");
  EXPECT_TRUE(ThrowsInputError([&] { detector.DetectFile(bad); }, {bad, "cannot read the image"}));
  EXPECT_TRUE(ThrowsInputError([&] { detector.Detect(cv::Mat()); }, {"empty image"}));
  EXPECT_TRUE(ThrowsInputError([&] { detector.Detect(cv::Mat(10, 10, CV_32F)); }, {"depth"}));
}

}  // namespace
}  // namespace sightline::apriltag
