// sightline backend: the laser pose-graph back end of `sightline explore`,
// run again offline on a run saved with `explore --save-log`, without the
// filters or the simulator: on the whole run or on the part up to a given
// distance (comparisons at equal distance), with other back-end settings.
// Inputs from the run directory: summary.json (the world and the sensor
// settings the run used), run.log.gz (scans, odometry, detections, truth),
// trajectory_estimated.tum (the filter's keyframes) and ekf_pose_fixes.txt
// (the camera EKF's robot-pose fixes). Same code as explore's back end
// (RunBackEnd, backend.h); the saved log rounds ranges to the millimetre,
// so figures match explore's to that rounding, not bit for bit.
#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>

#include "frontends/io/carmen.h"
#include "frontends/io/text_io.h"
#include "frontends/io/tum.h"
#include "frontends/io/world_file.h"
#include "tools/sightline/backend.h"
#include "tools/sightline/command.h"
#include "tools/sightline/explore_setup.h"

namespace sightline::cli {

namespace {

namespace fs = std::filesystem;

struct BackendArgs {
  std::string run;
  std::string world;  // empty: summary.json's
  std::string out;
  double at_m = 0.0;  // > 0: only the run up to this true distance
  int visits = laser_graph::LaserGraphOptions{}.max_visits_per_attempt;
  int threads = 0;
};

// A field of the run's summary.json, or an InputError naming the file.
const nlohmann::json& Field(const nlohmann::json& s, const std::string& file,
                            const std::string& name) {
  if (!s.is_object() || !s.contains(name) || s[name].is_null()) {
    throw InputError(file, 0, "no '" + name + "' (not a summary.json of sightline explore?)");
  }
  return s[name];
}
std::string StringField(const nlohmann::json& s, const std::string& file, const std::string& name) {
  const nlohmann::json& v = Field(s, file, name);
  if (!v.is_string()) throw InputError(file, 0, "'" + name + "' is not a string");
  return v.get<std::string>();
}
double NumberField(const nlohmann::json& s, const std::string& file, const std::string& name) {
  const nlohmann::json& v = Field(s, file, name);
  if (!v.is_number() || !std::isfinite(v.get<double>())) {
    throw InputError(file, 0, "'" + name + "' is not a finite number");
  }
  return v.get<double>();
}

int RunBackend(const BackendArgs& a) {
  const fs::path run(a.run);
  const std::string summary_file = (run / "summary.json").string();
  nlohmann::json s;
  try {
    s = nlohmann::json::parse(io::ReadTextFile(summary_file));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(summary_file, 0, std::string("not valid JSON: ") + e.what());
  }
  std::string world_file = a.world;
  if (world_file.empty()) {
    world_file = StringField(s, summary_file, "world");
    if (!fs::exists(world_file)) {
      throw InputError(
          summary_file, 0,
          "the run's world '" + world_file + "' does not exist from here: give --world");
    }
  }
  const std::string ekf_motion = StringField(s, summary_file, "ekf_motion");
  if (ekf_motion != "fix") {
    throw InputError(summary_file, 0,
                     "the run used --ekf-motion " + ekf_motion +
                         ": only runs with --ekf-motion fix (the default) can be replayed");
  }
  const std::string log_file = (run / "run.log.gz").string();
  const std::string fixes_file = (run / "ekf_pose_fixes.txt").string();
  const std::string trajectory_file = (run / "trajectory_estimated.tum").string();
  for (const std::string& f : {log_file, fixes_file}) {
    if (!fs::exists(f)) {
      throw InputError(f, 0, "missing: run `sightline explore` with --save-log to keep it");
    }
  }

  World world = io::ReadWorldFile(world_file);
  exploration::ExplorerOptions o;
  ApplySensorOverrides(NumberField(s, summary_file, "laser_range_m"),
                       NumberField(s, summary_file, "odometry_noise_scale"), &world, &o);
  ConfigureExplorerForWorld(world, &o);
  const RunLog log = io::ReadCarmenLog(log_file);
  if (log.scans.empty()) throw InputError(log_file, 0, "no laser scans");
  const std::vector<io::StampedPose2> trajectory = io::ReadTumTrajectory2d(trajectory_file);
  const std::vector<exploration::EkfPoseFix> fixes = ReadEkfPoseFixes(fixes_file);

  io::EnsureDirectory(a.out);
  const double up_to_m = a.at_m > 0.0 ? a.at_m : std::numeric_limits<double>::infinity();
  nlohmann::json block;
  try {
    block = RunBackEnd(world, o, log, trajectory, fixes, fs::path(a.out),
                       a.at_m > 0.0 ? "_smoothed_at" : "_smoothed", up_to_m, a.visits, a.threads);
  } catch (const InputError& e) {
    throw InputError(a.run, 0, std::string("the saved run does not fit together: ") + e.what());
  }
  const nlohmann::json result{{"run", a.run},
                              {"world", world_file},
                              {"seed", s.value("seed", nlohmann::json(nullptr))},
                              {"strategy", s.value("strategy", nlohmann::json(nullptr))},
                              {"laser_graph", block}};
  io::TextWriter json((fs::path(a.out) / "backend.json").string());
  json.Write(result.dump(2) + "\n");
  json.Commit();
  std::cout << result.dump(2) << std::endl;
  return kExitOk;
}

}  // namespace

void AddBackendCommand(CLI::App* app, CommandRunner* selected) {
  auto args = std::make_shared<BackendArgs>();
  CLI::App* b = AddCommand(app, "backend",
                           "run the laser pose-graph back end of an exploration again, offline, "
                           "on a run saved with `explore --save-log`",
                           selected, [args]() { return RunBackend(*args); });
  b->add_option("--run", args->run, "the run's directory (explore --out, with --save-log)")
      ->required()
      ->check(CLI::ExistingDirectory);
  b->add_option("--world", args->world,
                "the world file (default: the one the run's summary.json names)")
      ->check(CLI::ExistingFile);
  b->add_option("--at", args->at_m,
                "only the run up to this true distance, m (as explore --laser-graph-at): "
                "*_smoothed_at files")
      ->check(FiniteNumber(0.0, true));
  b->add_option("--visits", args->visits,
                "earlier visits of a place each loop-closure attempt is matched against (as "
                "explore --laser-graph-visits)")
      ->check(CLI::Range(1, 10))
      ->capture_default_str();
  b->add_option("--threads", args->threads, "worker threads, 0 = all cores")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  b->add_option("--out", args->out,
                "output directory: map, trajectory and cameras, and backend.json (may be the "
                "run's own directory, whose back-end files are then replaced)")
      ->required();
}

}  // namespace sightline::cli
