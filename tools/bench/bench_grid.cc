// Occupancy grid speed: what the RBPF does per particle and scan (integrate a
// 361-beam scan), what its scan matcher does ~10^9 times a run (cell reads),
// and what resampling does (copy a grid).
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "estimation/geometry/random.h"
#include "estimation/grid/occupancy_grid.h"

namespace {

using sightline::CellIndex;
using sightline::Pose2;
using sightline::Rng;
using sightline::grid::GridOptions;
using sightline::grid::OccupancyGrid;

constexpr int kBeams = 361;
constexpr double kIncrementRad = M_PI / (kBeams - 1);
constexpr double kMaxRangeM = 80.0;

struct Scan {
  std::vector<double> ranges_m;
  Pose2 pose_map_laser;
};

// Consecutive scans of a robot driving a loop in an 8 m x 5 m room (mean
// range ~3 m as in the MIT CSAIL log): 361 beams over 180 degrees, the poses
// 4 cm and 1 degree apart, like the scans a particle integrates one after
// another.
std::vector<Scan> RoomScans(int n) {
  const double x0 = -3.975, y0 = -2.475, x1 = 4.025, y1 = 2.525;
  std::vector<Scan> scans(n);
  for (int k = 0; k < n; ++k) {
    const double phase = 2 * M_PI * k / n;
    Scan& s = scans[k];
    s.pose_map_laser = Pose2(2.5 * std::cos(phase), 1.2 * std::sin(phase), phase + M_PI / 2);
    for (int i = 0; i < kBeams; ++i) {
      const double a = s.pose_map_laser.yaw - M_PI / 2 + i * kIncrementRad;
      const double dx = std::cos(a), dy = std::sin(a);
      double t = 1e9;
      if (dx > 0) t = std::min(t, (x1 - s.pose_map_laser.x) / dx);
      if (dx < 0) t = std::min(t, (x0 - s.pose_map_laser.x) / dx);
      if (dy > 0) t = std::min(t, (y1 - s.pose_map_laser.y) / dy);
      if (dy < 0) t = std::min(t, (y0 - s.pose_map_laser.y) / dy);
      s.ranges_m.push_back(t);
    }
  }
  return scans;
}

// Stress case: ranges uniform in [0.5, 5.5] m (mean 3 m) from random poses,
// 2% no-return readings cleared to 20 m, so cells keep changing and the
// working set (~150 tiles) exceeds the caches.
std::vector<Scan> RandomScans(int n, uint64_t seed) {
  Rng rng(seed);
  std::vector<Scan> scans(n);
  for (Scan& s : scans) {
    s.pose_map_laser =
        Pose2(rng.Uniform(-1.0, 1.0), rng.Uniform(-1.0, 1.0), rng.Uniform(-M_PI, M_PI));
    for (int i = 0; i < kBeams; ++i) {
      s.ranges_m.push_back(rng.Uniform() < 0.02 ? kMaxRangeM : rng.Uniform(0.5, 5.5));
    }
  }
  return scans;
}

// Cells the beams of 'scan' visit: |dx| + |dy| + 1 cells per beam.
double CellsVisited(const Scan& s, double res, double clear_m) {
  double cells = 0;
  const auto cell = [res](double v) { return std::floor(v / res); };
  for (int i = 0; i < kBeams; ++i) {
    const double a = s.pose_map_laser.yaw - M_PI / 2 + i * kIncrementRad;
    const double r = s.ranges_m[i] >= kMaxRangeM ? clear_m : s.ranges_m[i];
    const double x0 = s.pose_map_laser.x, y0 = s.pose_map_laser.y;
    cells += std::abs(cell(x0 + r * std::cos(a)) - cell(x0)) +
             std::abs(cell(y0 + r * std::sin(a)) - cell(y0)) + 1;
  }
  return cells;
}

double MeanRange(const std::vector<Scan>& scans) {
  double sum = 0;
  size_t n = 0;
  for (const Scan& s : scans) {
    for (double r : s.ranges_m) {
      if (r < kMaxRangeM) sum += r, ++n;
    }
  }
  return sum / n;
}

void Integrate(const Scan& s, OccupancyGrid* grid) {
  grid->IntegrateScan(s.ranges_m, -M_PI / 2, kIncrementRad, kMaxRangeM, s.pose_map_laser);
}

// Integration into a map that already holds these scans (a particle's map
// in steady state).
void RunIntegrate(benchmark::State& state, const std::vector<Scan>& scans) {
  OccupancyGrid grid{GridOptions()};
  for (const Scan& s : scans) Integrate(s, &grid);
  double cells = 0;
  for (const Scan& s : scans) {
    cells += CellsVisited(s, grid.resolution_m(), grid.options().max_integration_range_m);
  }
  size_t i = 0;
  for (auto _ : state) {
    Integrate(scans[i++ % scans.size()], &grid);
    benchmark::DoNotOptimize(grid.Information());
  }
  const double cells_per_scan = cells / scans.size();
  state.counters["mean_range_m"] = MeanRange(scans);
  state.counters["cells_per_scan"] = cells_per_scan;
  state.counters["cells_per_s"] =
      benchmark::Counter(cells_per_scan, benchmark::Counter::kIsIterationInvariantRate);
}

void BM_IntegrateScanRoom(benchmark::State& state) { RunIntegrate(state, RoomScans(400)); }
BENCHMARK(BM_IntegrateScanRoom)->Unit(benchmark::kMicrosecond);

void BM_IntegrateScanRandom(benchmark::State& state) { RunIntegrate(state, RandomScans(64, 1)); }
BENCHMARK(BM_IntegrateScanRandom)->Unit(benchmark::kMicrosecond);

// After resampling: the particle's map is a fresh copy, so the scan first
// clones every tile it touches (and the copy's own tiles are freed after).
void BM_CopyThenIntegrateScan(benchmark::State& state) {
  const std::vector<Scan> scans = RoomScans(400);
  OccupancyGrid grid{GridOptions()};
  for (const Scan& s : scans) Integrate(s, &grid);
  size_t i = 0;
  for (auto _ : state) {
    OccupancyGrid copy = grid;
    Integrate(scans[i++ % scans.size()], &copy);
    benchmark::DoNotOptimize(copy.Information());
    state.counters["tiles_cloned"] = static_cast<double>(copy.NumUniqueTiles());
  }
}
BENCHMARK(BM_CopyThenIntegrateScan)->Unit(benchmark::kMicrosecond);

// Cell reads around beam end points, in the scan matcher's pattern (a 3x3
// neighbourhood per end point) over the mapped 8 m x 5 m room.
struct ReadFixture {
  OccupancyGrid grid{GridOptions()};
  std::vector<CellIndex> cells;

  ReadFixture() {
    const std::vector<Scan> scans = RoomScans(400);
    for (const Scan& s : scans) Integrate(s, &grid);
    Rng rng(4);
    for (int i = 0; i < 4096; ++i) {
      const CellIndex c = grid.WorldToCell({rng.Uniform(-4.0, 4.0), rng.Uniform(-2.5, 2.5)});
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) cells.push_back({c.x + dx, c.y + dy});
      }
    }
  }
};

const ReadFixture& Reads() {
  static const ReadFixture f;
  return f;
}

template <typename Read>
void RunReads(benchmark::State& state, Read read) {
  const ReadFixture& f = Reads();
  for (auto _ : state) {
    double sum = 0;
    for (const CellIndex& c : f.cells) sum += read(f.grid, c);
    benchmark::DoNotOptimize(sum);
  }
  state.counters["ns_per_read"] = benchmark::Counter(
      static_cast<double>(f.cells.size()),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void BM_At(benchmark::State& state) {
  RunReads(state, [](const OccupancyGrid& g, const CellIndex& c) { return g.At(c).log_odds; });
}
BENCHMARK(BM_At);

void BM_IsOccupied(benchmark::State& state) {
  RunReads(state, [](const OccupancyGrid& g, const CellIndex& c) { return g.IsOccupied(c); });
}
BENCHMARK(BM_IsOccupied);

void BM_Probability(benchmark::State& state) {
  RunReads(state, [](const OccupancyGrid& g, const CellIndex& c) { return g.Probability(c); });
}
BENCHMARK(BM_Probability);

void BM_HitPosition(benchmark::State& state) {
  RunReads(state, [](const OccupancyGrid& g, const CellIndex& c) { return g.HitPosition(c).x(); });
}
BENCHMARK(BM_HitPosition);

// Copying a fully allocated 60 m x 60 m grid at 5 cm (19 x 19 tiles of
// 64 x 64 cells, 23 MB): only the tile pointers are copied.
void BM_Copy60mGrid(benchmark::State& state) {
  OccupancyGrid grid{GridOptions()};
  const int cells = static_cast<int>(std::lround(60.0 / grid.resolution_m()));
  for (int y = 0; y < cells; y += OccupancyGrid::kTileSize / 2) {
    for (int x = 0; x < cells; x += OccupancyGrid::kTileSize / 2) grid.AddLogOdds({x, y}, 1.0f);
  }
  for (auto _ : state) {
    OccupancyGrid copy = grid;
    benchmark::DoNotOptimize(&copy);
  }
  state.counters["tiles"] = static_cast<double>(grid.NumTiles());
  state.counters["grid_MB"] = static_cast<double>(grid.MemoryBytes()) / 1e6;
}
BENCHMARK(BM_Copy60mGrid)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
