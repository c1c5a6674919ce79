// sightline world: generate the synthetic worlds and summarize world files.
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "frontends/io/map_server.h"
#include "frontends/io/text_io.h"
#include "frontends/io/world_file.h"
#include "frontends/sim/world_gen.h"
#include "tools/sightline/command.h"

namespace sightline::cli {

namespace {

struct GenerateArgs {
  std::string kind = "corridor";
  std::string out;
  sim::GeneratedWorldOptions options;
};

int RunGenerate(GenerateArgs args) {
  args.options.kind = args.kind == "loop" ? sim::GeneratedWorldOptions::Kind::kLoop
                                          : sim::GeneratedWorldOptions::Kind::kCorridor;
  World world = sim::GenerateWorld(args.options);
  io::EnsureDirectory(args.out);
  const std::string map_yaml = (std::filesystem::path(args.out) / "map.yaml").string();
  io::WriteMapServer(world.map, map_yaml);
  const std::string world_yaml = (std::filesystem::path(args.out) / "world.yaml").string();
  io::WriteWorldFile(world, world_yaml, "map.yaml");
  // Read back: what we ship must load.
  const World check = io::ReadWorldFile(world_yaml);
  nlohmann::json j{{"world", world_yaml},
                   {"map", map_yaml},
                   {"cameras", check.cameras.size()},
                   {"size_m",
                    {check.map.width() * check.map.resolution_m(),
                     check.map.height() * check.map.resolution_m()}}};
  std::cout << j.dump(2) << std::endl;
  return kExitOk;
}

int RunInfo(const std::string& path) {
  const World w = io::ReadWorldFile(path);
  nlohmann::json cams = nlohmann::json::array();
  for (const CameraSpec& c : w.cameras) {
    const Eigen::Vector3d t = c.pose_map_camera.translation();
    cams.push_back({{"id", c.id},
                    {"position", {t.x(), t.y(), t.z()}},
                    {"resolution", {c.intrinsics.width, c.intrinsics.height}},
                    {"hfov_deg", c.intrinsics.HorizontalFov() * 180.0 / M_PI},
                    {"max_range_m", c.max_detection_range_m}});
  }
  nlohmann::json j{
      {"name", w.name},
      {"map", w.map_path},
      {"map_cells", {w.map.width(), w.map.height()}},
      {"resolution_m", w.map.resolution_m()},
      {"free_area_m2", static_cast<double>(w.map.CountFree()) * w.map.geometry().CellArea()},
      {"start", {w.start_pose_map_robot.x, w.start_pose_map_robot.y, w.start_pose_map_robot.yaw}},
      {"laser",
       {{"beams", w.laser.beams},
        {"fov_deg", w.laser.fov_rad * 180.0 / M_PI},
        {"max_range_m", w.laser.max_range_m}}},
      {"target_tags", w.target.tags.size()},
      {"cameras", cams}};
  std::cout << j.dump(2) << std::endl;
  return kExitOk;
}

}  // namespace

void AddWorldCommand(CLI::App* app, CommandRunner* selected) {
  CLI::App* world = app->add_subcommand("world", "Generate or inspect world files");
  world->require_subcommand(1);

  auto gen = std::make_shared<GenerateArgs>();
  CLI::App* g =
      AddCommand(world, "generate", "Write a synthetic corridor (no loop) or single-loop world",
                 selected, [gen]() { return RunGenerate(*gen); });
  g->add_option("--kind", gen->kind, "corridor or loop")
      ->check(CLI::IsMember({"corridor", "loop"}))
      ->capture_default_str();
  g->add_option("--out", gen->out, "output directory (map.pgm, map.yaml, world.yaml)")->required();
  g->add_option("--resolution", gen->options.resolution_m, "m per cell")->capture_default_str();
  g->add_option("--length", gen->options.length_m, "corridor length / loop width, m")
      ->capture_default_str();
  g->add_option("--width", gen->options.corridor_width_m, "corridor width, m")
      ->capture_default_str();
  g->add_option("--camera-spacing", gen->options.camera_spacing_m, "m between cameras")
      ->capture_default_str();

  auto info_path = std::make_shared<std::string>();
  CLI::App* i = AddCommand(world, "info", "Load a world file and print a JSON summary", selected,
                           [info_path]() { return RunInfo(*info_path); });
  i->add_option("world", *info_path, "world file")->required()->check(CLI::ExistingFile);
}

}  // namespace sightline::cli
