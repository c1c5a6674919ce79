// Simulator speed: laser ray casting and a whole survey drive of the hospital.
#include <benchmark/benchmark.h>

#include "frontends/io/path_file.h"
#include "frontends/io/world_file.h"
#include "frontends/sim/simulator.h"

namespace {

const std::string kData = SIGHTLINE_DATA_DIR;

const sightline::World& Hospital() {
  static const sightline::World w =
      sightline::io::ReadWorldFile(kData + "/worlds/hospital/world.yaml");
  return w;
}

void BM_SimulateScan(benchmark::State& state) {
  sightline::sim::Simulator sim(Hospital(), {}, 1);
  for (auto _ : state) {
    sightline::LaserScan scan = sim.SimulateScan();
    benchmark::DoNotOptimize(scan.ranges_m.data());
  }
  state.counters["beams_per_s"] = benchmark::Counter(static_cast<double>(Hospital().laser.beams),
                                                     benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_SimulateScan)->Unit(benchmark::kMicrosecond);

void BM_SimulateHospitalSurvey(benchmark::State& state) {
  const auto path = sightline::io::ReadPathFile(kData + "/worlds/hospital/demo_path.txt");
  double sim_seconds = 0;
  for (auto _ : state) {
    sightline::sim::Simulator sim(Hospital(), {}, 1);
    sim.DrivePath(path);
    sim_seconds = sim.time_s();
    benchmark::DoNotOptimize(sim.log().scans.size());
  }
  state.counters["simulated_s"] = sim_seconds;
  state.counters["realtime_factor"] =
      benchmark::Counter(sim_seconds, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_SimulateHospitalSurvey)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
