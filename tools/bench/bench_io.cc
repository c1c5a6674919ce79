// Reading speed of the file formats on the shipped real data.
#include <benchmark/benchmark.h>

#include "frontends/io/carmen.h"
#include "frontends/io/g2o.h"
#include "frontends/io/map_server.h"

namespace {

const std::string kData = SIGHTLINE_DATA_DIR;

void BM_ReadCarmenCsail(benchmark::State& state) {
  size_t scans = 0;
  for (auto _ : state) {
    const sightline::RunLog log = sightline::io::ReadCarmenLog(kData + "/slam/mit-csail.clf.gz");
    scans = log.scans.size();
    benchmark::DoNotOptimize(scans);
  }
  state.counters["scans"] = static_cast<double>(scans);
  state.counters["scans_per_s"] =
      benchmark::Counter(static_cast<double>(scans), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_ReadCarmenCsail)->Unit(benchmark::kMillisecond);

void BM_ReadG2o(benchmark::State& state, const std::string& file) {
  size_t edges = 0;
  for (auto _ : state) {
    const sightline::io::G2oGraph g = sightline::io::ReadG2o(kData + "/posegraph/" + file);
    edges = g.num_edges();
    benchmark::DoNotOptimize(edges);
  }
  state.counters["edges"] = static_cast<double>(edges);
}
BENCHMARK_CAPTURE(BM_ReadG2o, sphere2500, std::string("sphere2500.g2o.gz"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ReadG2o, manhattan, std::string("sesync_manhattan.g2o.gz"))
    ->Unit(benchmark::kMillisecond);

void BM_ReadHospitalMap(benchmark::State& state) {
  for (auto _ : state) {
    auto m = sightline::io::ReadMapServer(kData + "/maps/hospital/hospital.yaml");
    benchmark::DoNotOptimize(m.map.cells().data());
  }
}
BENCHMARK(BM_ReadHospitalMap)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
