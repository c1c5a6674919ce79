#include "frontends/calibration/run_log_images.h"

#include <filesystem>
#include <utility>

#include "estimation/geometry/error.h"

namespace sightline::calibration {

std::string ResolveImagePath(const std::string& image_path, const std::string& log_path) {
  const std::filesystem::path p(image_path);
  if (p.is_absolute()) return p.string();
  return (std::filesystem::path(log_path).parent_path() / p).lexically_normal().string();
}

RunLog DetectTargetInImages(const RunLog& log, const std::string& log_path,
                            const TargetModel& target, const apriltag::DetectorOptions& options,
                            ImageDetectionReport* report) {
  ImageDetectionReport local;
  ImageDetectionReport& r = report != nullptr ? *report : local;
  r = ImageDetectionReport();
  apriltag::TagDetector detector(options);
  RunLog out = log.WithoutMessages();
  for (size_t m = 0; m < log.order.size(); ++m) {
    const RunLog::MessageRef& ref = log.order[m];
    switch (ref.type) {
      default:
        out.AddFrom(log, ref);
        break;
      case RunLog::MessageType::kImage: {
        const CameraImage& image = log.images[ref.index];
        ++r.images;
        const std::string path = ResolveImagePath(image.image_path, log_path);
        std::vector<apriltag::TagDetection> found;
        try {
          found = detector.DetectFile(path);
        } catch (const InputError& e) {
          ++r.unreadable;
          r.problems.push_back({ref.index, "unreadable_image", e.what()});
          break;
        }
        int on_target = 0, foreign = 0;
        for (const apriltag::TagDetection& t : found) {
          if (t.family != target.family || target.FindTag(t.id) == nullptr) {
            ++foreign;
            continue;
          }
          TargetDetection d;
          d.time_s = image.time_s;
          d.camera_id = image.camera_id;
          d.tag_id = t.id;
          d.corners_px = t.corners_px;
          d.image_path = image.image_path;
          out.Add(d);
          ++on_target;
        }
        r.detections += on_target;
        if (foreign > 0) {
          r.foreign_tags += foreign;
          r.problems.push_back({ref.index, "foreign_tags",
                                path + ": " + std::to_string(foreign) +
                                    " tag(s) that are not on the target (dropped)"});
        }
        if (on_target == 0) {
          ++r.without_target_tags;
          r.problems.push_back({ref.index, "no_target_tags", path + ": no tag of the target"});
        } else {
          r.views[image.camera_id].push_back(path);
        }
        break;
      }
    }
    r.source_message.resize(out.order.size(), m);
  }
  return out;
}

}  // namespace sightline::calibration
