// sightline intrinsics: intrinsic calibration from images of a chessboard or
// of the robot's AprilTag target (frontends/calibration/intrinsics.h).
// Writes the camera YAML (cameras.yaml format, status 'intrinsics') when
// asked, prints a JSON report on stdout and a summary plus one warning per
// skipped image on stderr.
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "estimation/geometry/error.h"
#include "frontends/calibration/intrinsics.h"
#include "frontends/io/cameras_yaml.h"
#include "frontends/io/world_file.h"
#include "tools/sightline/command.h"

namespace sightline::cli {

namespace {

struct IntrinsicsArgs {
  std::vector<std::string> images;
  std::string board;
  std::string out;
  std::string camera_id = "camera";
  bool fix_k3 = false;
};

calibration::BoardSpec ParseBoard(const std::string& text) {
  const std::string target_prefix = "target:";
  if (text.rfind(target_prefix, 0) == 0) {
    const std::string world = text.substr(target_prefix.size());
    if (world.empty()) throw InputError("--board target:WORLD needs a world file");
    return calibration::TagTargetBoard(io::ReadWorldFile(world).target);
  }
  return calibration::ParseChessboardSpec(text);
}

int RunIntrinsics(const IntrinsicsArgs& args) {
  const calibration::BoardSpec board = ParseBoard(args.board);
  calibration::IntrinsicsOptions options;
  options.fix_k3 = args.fix_k3;
  const calibration::IntrinsicsResult r =
      calibration::CalibrateIntrinsicsFromFiles(args.images, board, options);

  const CameraIntrinsics& k = r.camera;
  if (!args.out.empty()) {
    io::CameraRecord record;
    record.camera.id = args.camera_id;
    record.camera.intrinsics = k;
    record.seen = false;
    record.intrinsics_only = true;
    io::WriteCamerasYaml({record}, args.out);
  }
  nlohmann::json views = nlohmann::json::array();
  for (const calibration::ViewReport& v : r.views) {
    nlohmann::json j{{"image", v.name}, {"used", v.used}};
    if (v.used) {
      j["points"] = v.points;
      j["rms_px"] = v.rms_px;
    } else {
      j["reason"] = v.reason;
    }
    views.push_back(j);
  }
  const nlohmann::json j{
      {"board", board.Describe()},
      {"images", args.images.size()},
      {"views_used", r.views_used},
      {"views_rejected", r.views_rejected},
      {"points", r.points},
      {"rms_px", r.rms_px},
      {"resolution", {k.width, k.height}},
      {"camera_matrix", {k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0}},
      {"distortion", k.distortion},
      {"out", args.out.empty() ? nlohmann::json(nullptr) : nlohmann::json(args.out)},
      {"views", views},
  };
  std::cout << j.dump(2) << "\n";
  for (const calibration::ViewReport& v : r.views) {
    if (!v.used)
      std::cerr << "sightline intrinsics: warning: " << v.name << ": skipped, " << v.reason << "\n";
  }
  std::cerr << "RMS " << r.rms_px << " px over " << r.views_used << " views (" << r.views_rejected
            << " skipped); fx " << k.fx << " fy " << k.fy << " cx " << k.cx << " cy " << k.cy
            << "\n";
  return kExitOk;
}

}  // namespace

void AddIntrinsicsCommand(CLI::App* app, CommandRunner* selected) {
  auto args = std::make_shared<IntrinsicsArgs>();
  CLI::App* sub = AddCommand(app, "intrinsics",
                             "intrinsic calibration (OpenCV) from chessboard or tag-target images",
                             selected, [args]() { return RunIntrinsics(*args); });
  sub->add_option("--images", args->images,
                  "calibration images; unreadable ones and ones without the board are skipped "
                  "with a warning")
      ->required();
  sub->add_option("--board", args->board,
                  "chessboard:COLSxROWS:SQUARE_M (inner corners, e.g. chessboard:9x6:0.025) or "
                  "target:WORLD (the AprilTag target of a world file)")
      ->required();
  sub->add_option("--out", args->out, "camera YAML to write (cameras.yaml format)");
  sub->add_option("--camera-id", args->camera_id, "camera id in the YAML")->capture_default_str();
  sub->add_flag("--fix-k3", args->fix_k3, "keep the sixth-order radial term k3 at 0");
}

}  // namespace sightline::cli
