// The camera frames of a run log (SL_IMAGE) through the AprilTag detector:
// the offline job's path for a network that recorded images instead of
// detections, and the views its intrinsic calibration uses.
#ifndef SIGHTLINE_FRONTENDS_CALIBRATION_RUN_LOG_IMAGES_H_
#define SIGHTLINE_FRONTENDS_CALIBRATION_RUN_LOG_IMAGES_H_

#include <map>
#include <string>
#include <vector>

#include "frontends/apriltag/detector.h"
#include "frontends/sensors/run_log.h"

namespace sightline::calibration {

struct ImageProblem {
  size_t image = 0;  // index into RunLog::images
  std::string kind;  // "unreadable_image", "no_target_tags", "foreign_tags"
  std::string message;
};

struct ImageDetectionReport {
  int images = 0;
  int unreadable = 0;
  int without_target_tags = 0;  // readable, but no tag of the target found
  int foreign_tags = 0;         // tags found that are not on the target (dropped)
  int detections = 0;           // target-tag detections added to the log
  std::vector<ImageProblem> problems;
  // Per camera, the absolute paths of its readable images with target tags.
  std::map<std::string, std::vector<std::string>> views;
  // For each message of the returned log (its 'order'), the index into the
  // input log's 'order' of the message it comes from (an image's detections:
  // the image), e.g. to keep the file lines of warnings.
  std::vector<size_t> source_message;
};

// The path of an SL_IMAGE as the log names it, resolved against the log's
// folder when relative.
std::string ResolveImagePath(const std::string& image_path, const std::string& log_path);

// 'log' with every SL_IMAGE replaced, at its place in the message order, by
// the detections of the target's tags the detector finds in it (corner order
// and pixel convention of the detector, as SL_DETECTION). Images that cannot
// be read, or show none of the target's tags, are dropped and reported; the
// rest of the log is kept as it is. 'log_path' resolves relative image paths.
RunLog DetectTargetInImages(const RunLog& log, const std::string& log_path,
                            const TargetModel& target, const apriltag::DetectorOptions& options,
                            ImageDetectionReport* report);

}  // namespace sightline::calibration

#endif  // SIGHTLINE_FRONTENDS_CALIBRATION_RUN_LOG_IMAGES_H_
