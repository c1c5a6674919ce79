// Exploration decision speed (issue #6 target: one hospital decision with 30
// particles, 5 cm grid and all candidate actions under 0.5 s on 2 cores),
// and how the cost of one candidate grows with path length and particles.
// The state: the hospital world after the first part of its demo drive
// (down the west corridor past four cameras), as an exploring robot has it.
#include <benchmark/benchmark.h>

#include <limits>
#include <map>
#include <memory>

#include "exploration/explorer/explorer.h"
#include "exploration/explorer/information_gain.h"
#include "frontends/io/path_file.h"
#include "frontends/io/world_file.h"
#include "frontends/sim/simulator.h"

namespace {

using namespace sightline;
using namespace sightline::exploration;

const std::string kData = SIGHTLINE_DATA_DIR;

const World& Hospital() {
  static const World w = io::ReadWorldFile(kData + "/worlds/hospital/world.yaml");
  return w;
}

// An explorer fed with the first 'waypoints' of a path file's drive.
std::unique_ptr<Explorer> Explored(int particles, int threads, const std::string& path_file,
                                   size_t waypoints) {
  const World& world = Hospital();
  ExplorerOptions o;
  o.rbpf.num_particles = particles;
  o.strategy.threads = threads;
  ConfigureForWorld(world, &o);
  const std::vector<camnet::NetworkCamera> cameras = NetworkCamerasOf(world);
  auto e = std::make_unique<Explorer>(o, world.target, cameras, world.start_pose_map_robot, 1);
  std::vector<Waypoint> path = io::ReadPathFile(kData + "/worlds/hospital/" + path_file);
  path.resize(std::min(path.size(), waypoints));
  sim::Simulator sim(world, {}, 1);
  sim.DrivePath(path);
  const RunLog& log = sim.log();
  for (const RunLog::MessageRef& r : log.order) {
    if (r.type == RunLog::MessageType::kOdometry) e->AddOdometry(log.odometry[r.index]);
    if (r.type == RunLog::MessageType::kLaser) e->AddScan(log.scans[r.index]);
    if (r.type == RunLog::MessageType::kDetection) e->AddDetection(log.detections[r.index]);
  }
  return e;
}

Explorer& Cached(int particles, int threads) {
  static std::map<std::pair<int, int>, std::unique_ptr<Explorer>> cache;
  auto& e = cache[{particles, threads}];
  if (!e) e = Explored(particles, threads, "demo_path.txt", 6);
  return *e;
}

// Times explorer.Decide() and reports what the decision had before it.
void TimeDecisions(benchmark::State& state, Explorer& e) {
  size_t candidates = 0;
  double path_m = 0.0;
  for (auto _ : state) {
    const Decision d = e.Decide();
    candidates = d.candidates.size();
    path_m = 0.0;
    for (const CandidateAction& a : d.candidates) path_m += a.length_m;
  }
  state.counters["candidates"] = static_cast<double>(candidates);
  state.counters["mean_path_m"] = candidates > 0 ? path_m / static_cast<double>(candidates) : 0.0;
  state.counters["cameras_mapped"] = static_cast<double>(e.ekf().MappedCameraIds().size());
  state.counters["filter_updates"] = static_cast<double>(e.rbpf().num_updates());
}

// One whole infogain decision: costmap, cost field, frontiers, every
// candidate action with its E[I] over both filters.
void BM_InfoGainDecision(benchmark::State& state) {
  TimeDecisions(state, Cached(static_cast<int>(state.range(0)), static_cast<int>(state.range(1))));
}
BENCHMARK(BM_InfoGainDecision)
    ->ArgNames({"particles", "threads"})
    ->Args({30, 2})
    ->Args({30, 1})
    ->Args({10, 2})
    ->Args({60, 2})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5);

// The same decision in the middle of an exploration run: after the first
// 600 m of infogain seed 3's drive (bench_path_600m.txt: most of the floor
// mapped, seven cameras, some 1650 filter updates of trajectory). Driven
// along a fixed path, so the state does not change with the planner.
void BM_InfoGainDecisionMidRun(benchmark::State& state) {
  static std::map<int, std::unique_ptr<Explorer>> cache;
  const int threads = static_cast<int>(state.range(0));
  auto& e = cache[threads];
  if (!e) e = Explored(30, threads, "bench_path_600m.txt", std::numeric_limits<size_t>::max());
  TimeDecisions(state, *e);
}
BENCHMARK(BM_InfoGainDecisionMidRun)
    ->ArgNames({"threads"})
    ->Arg(2)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5);

// E[I] of one straight path back along the west corridor, per filter.
void BM_CandidateGain(benchmark::State& state) {
  Explorer& e = Cached(static_cast<int>(state.range(0)), 2);
  const double length = static_cast<double>(state.range(1));
  const bool rbpf = state.range(2) == 0;
  const Pose2 from = e.EstimatedPose();
  PlannedPath path;
  // Back the way the robot came (mapped corridor, cameras in view).
  const double yaw = from.yaw + M_PI;
  for (double s = 0.0; s <= length + 1e-9; s += 0.25) {
    path.poses_map_robot.emplace_back(from.x + s * std::cos(yaw), from.y + s * std::sin(yaw), yaw);
  }
  const Belief* b = rbpf ? static_cast<const Belief*>(&e.rbpf()) : &e.ekf();
  const std::vector<double> now{b->Entropy()};
  double gain = 0.0;
  for (auto _ : state) {
    gain = ExpectedInformationGain({b}, now, path, 1, Rng(3)).total_nats;
  }
  state.counters["gain_nats"] = gain;
  state.SetLabel(rbpf ? "rbpf" : "ekf");
}
BENCHMARK(BM_CandidateGain)
    ->ArgNames({"particles", "path_m", "ekf"})
    ->ArgsProduct({{10, 30, 60}, {5, 10, 20}, {0}})
    ->Args({30, 5, 1})
    ->Args({30, 10, 1})
    ->Args({30, 20, 1})
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
