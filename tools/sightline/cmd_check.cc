// sightline check: validate data files of any supported format and print what
// they hold. The first problem is reported as file:line: problem (exit 1).
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "frontends/io/cameras_yaml.h"
#include "frontends/io/carmen.h"
#include "frontends/io/g2o.h"
#include "frontends/io/map_server.h"
#include "frontends/io/path_file.h"
#include "frontends/io/text_io.h"
#include "frontends/io/tum.h"
#include "frontends/io/world_file.h"
#include "tools/sightline/command.h"

namespace sightline::cli {

namespace {

struct CheckArgs {
  std::vector<std::string> files;
  std::string format = "auto";
};

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// The format of 'path' from its extension (and, for YAML, its top-level keys).
std::string DetectFormat(const std::string& path) {
  std::filesystem::path p(Lower(path));
  if (p.extension() == ".gz") p.replace_extension();
  const std::string ext = p.extension().string();
  if (ext == ".clf" || ext == ".log" || ext == ".carmen") return "carmen";
  if (ext == ".g2o") return "g2o";
  if (ext == ".tum") return "tum";
  if (ext == ".path") return "path";
  if (ext == ".yaml" || ext == ".yml") {
    YAML::Node root;
    try {
      root = YAML::LoadFile(path);
    } catch (const YAML::Exception& e) {
      throw InputError(path, e.mark.line + 1, "not valid YAML: " + e.msg);
    }
    if (root.IsMap() && root["image"]) return "map";
    if (root.IsMap() && root["map"]) return "world";
    if (root.IsMap() && root["cameras"]) return "cameras";
    throw InputError(path, 0,
                     "YAML file is not a map_server map, world or cameras file "
                     "(no 'image', 'map' or 'cameras' key); use --format");
  }
  throw InputError(path, 0,
                   "cannot tell the format from the extension '" + ext +
                       "'; use --format carmen|g2o|tum|map|world|cameras|path");
}

nlohmann::json CheckOne(const std::string& path, const std::string& format) {
  nlohmann::json j{{"file", path}, {"format", format}};
  if (format == "carmen") {
    io::CarmenReadReport report;
    const RunLog log = io::ReadCarmenLog(path, {}, &report);
    j["lines"] = report.lines;
    j["odometry"] = log.odometry.size();
    j["scans"] = log.scans.size();
    j["detections"] = log.detections.size();
    j["images"] = log.images.size();
    j["true_poses"] = log.true_poses.size();
    j["cameras"] = log.cameras.size();
    j["params"] = log.params.size();
    nlohmann::json skipped = nlohmann::json::object();
    for (const auto& [type, n] : report.skipped_types) skipped[type] = n;
    j["skipped_types"] = skipped;
    if (!log.order.empty()) {
      j["time_span_s"] = {log.MessageTime(log.order.front()), log.MessageTime(log.order.back())};
    }
  } else if (format == "g2o") {
    io::G2oReadReport report;
    const io::G2oGraph g = io::ReadG2o(path, {}, &report);
    j["dimension"] = g.dimension;
    j["vertices"] = g.num_vertices();
    j["edges"] = g.num_edges();
    j["fixed"] = g.fixed.size();
    j["vertices_created_from_edges"] = report.created_vertices;
  } else if (format == "tum") {
    const auto poses = io::ReadTumTrajectory(path);
    j["poses"] = poses.size();
    j["time_span_s"] = {poses.front().time_s, poses.back().time_s};
  } else if (format == "map") {
    const io::LoadedMap m = io::ReadMapServer(path);
    j["cells"] = {m.map.width(), m.map.height()};
    j["resolution_m"] = m.map.resolution_m();
    j["free_area_m2"] = static_cast<double>(m.map.CountFree()) * m.map.geometry().CellArea();
  } else if (format == "world") {
    const World w = io::ReadWorldFile(path);
    j["name"] = w.name;
    j["cameras"] = w.cameras.size();
    j["target_tags"] = w.target.tags.size();
  } else if (format == "cameras") {
    const auto cams = io::ReadCamerasYaml(path);
    j["cameras"] = cams.size();
  } else if (format == "path") {
    j["waypoints"] = io::ReadPathFile(path).size();
  } else {
    throw InputError("unknown --format '" + format + "'");
  }
  j["ok"] = true;
  return j;
}

int RunCheck(const CheckArgs& args) {
  nlohmann::json all = nlohmann::json::array();
  int failures = 0;
  for (const std::string& f : args.files) {
    try {
      const std::string fmt = args.format == "auto" ? DetectFormat(f) : args.format;
      all.push_back(CheckOne(f, fmt));
    } catch (const InputError& e) {
      ++failures;
      std::cerr << "sightline: error: " << e.what() << "\n";
      all.push_back({{"file", f}, {"ok", false}, {"error", e.what()}});
    }
  }
  std::cout << all.dump(2) << std::endl;
  return failures == 0 ? kExitOk : kExitInputError;
}

}  // namespace

void AddCheckCommand(CLI::App* app, CommandRunner* selected) {
  auto args = std::make_shared<CheckArgs>();
  CLI::App* sub = AddCommand(app, "check",
                             "Validate data files (CARMEN/run logs, g2o, TUM, maps, worlds, "
                             "cameras, paths) and print a JSON summary of each",
                             selected, [args]() { return RunCheck(*args); });
  sub->add_option("files", args->files, "files to check")->required();
  sub->add_option("--format", args->format, "auto|carmen|g2o|tum|map|world|cameras|path")
      ->check(CLI::IsMember({"auto", "carmen", "g2o", "tum", "map", "world", "cameras", "path"}))
      ->capture_default_str();
}

}  // namespace sightline::cli
