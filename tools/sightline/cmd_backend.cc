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

#include "estimation/laser_graph/laser_graph.h"
#include "frontends/io/text_io.h"
#include "tools/sightline/backend.h"
#include "tools/sightline/command.h"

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
  bool cameras_in_graph = true;
};

int RunBackend(const BackendArgs& a) {
  const double up_to_m = a.at_m > 0.0 ? a.at_m : std::numeric_limits<double>::infinity();
  nlohmann::json s;
  const nlohmann::json block =
      BackEndOfSavedRun(a.run, a.world, up_to_m, a.visits, a.threads, fs::path(a.out),
                        a.at_m > 0.0 ? "_smoothed_at" : "_smoothed", a.cameras_in_graph, &s);
  const nlohmann::json result{{"run", a.run},
                              {"world", a.world.empty() ? s.value("world", "") : a.world},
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
  b->add_flag("--cameras,!--no-cameras", args->cameras_in_graph,
              "the camera detections join the graph where it closes a loop the filter missed "
              "(as explore's --laser-graph-cameras; on by default)");
  b->add_option("--threads", args->threads, "worker threads, 0 = all cores")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  b->add_option("--out", args->out,
                "output directory: map, trajectory and cameras, and backend.json (may be the "
                "run's own directory, whose back-end files are then replaced)")
      ->required();
}

}  // namespace sightline::cli
