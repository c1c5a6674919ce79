// Planning speed on the hospital (26.55 m x 58.2 m): what the explorer does
// per decision. Build the cost map, run one Dijkstra cost field from the
// robot, find the frontiers and price every frontier goal; plus one A*, one
// smoothing and the whole decision. Two maps: the floor plan file
// (data/maps/hospital, everything known) and the map a perfectly localized
// robot builds on the demo drive (data/worlds/hospital, with frontiers).
#include <benchmark/benchmark.h>

#include <string>

#include "exploration/planning/costmap.h"
#include "exploration/planning/frontiers.h"
#include "exploration/planning/grid_planner.h"
#include "frontends/io/map_server.h"
#include "frontends/io/path_file.h"
#include "frontends/io/world_file.h"
#include "frontends/sim/simulator.h"

namespace {

using sightline::CellIndex;
using sightline::OccupancyMap;
using sightline::grid::OccupancyGrid;
namespace planning = sightline::planning;

const std::string kData = SIGHTLINE_DATA_DIR;
const Eigen::Vector2d kStart(0.0, 9.5);       // the hospital world's start
const Eigen::Vector2d kFarGoal(10.5, -33.5);  // a demo waypoint 47 m away

// The floor plan's known cells written into a grid (free at the lower
// log-odds clamp, occupied at the upper).
const OccupancyGrid& MapFileGrid() {
  static const OccupancyGrid* grid = [] {
    const OccupancyMap map =
        sightline::io::ReadMapServer(kData + "/maps/hospital/hospital_trinary.yaml").map;
    sightline::grid::GridOptions options;
    auto* g = new OccupancyGrid(options);
    for (int y = 0; y < map.height(); ++y) {
      for (int x = 0; x < map.width(); ++x) {
        if (map.at({x, y}) == OccupancyMap::kUnknown) continue;
        g->AddLogOdds(g->WorldToCell(map.geometry().CellCenter({x, y})),
                      map.IsOccupied({x, y}) ? options.log_odds_max : options.log_odds_min);
      }
    }
    return g;
  }();
  return *grid;
}

// Every scan of the simulated demo drive integrated at its true pose.
const OccupancyGrid& DemoDriveGrid() {
  static const OccupancyGrid* grid = [] {
    sightline::World world = sightline::io::ReadWorldFile(kData + "/worlds/hospital/world.yaml");
    world.cameras.clear();
    sightline::sim::SimulatorOptions options;
    options.simulate_cameras = false;
    sightline::sim::Simulator sim(world, options, 1);
    sim.DrivePath(sightline::io::ReadPathFile(kData + "/worlds/hospital/demo_path.txt"));
    const sightline::RunLog& log = sim.log();
    auto* g = new OccupancyGrid(sightline::grid::GridOptions{});
    size_t t = 0;
    for (const sightline::LaserScan& s : log.scans) {
      while (t + 1 < log.true_poses.size() && log.true_poses[t + 1].time_s <= s.time_s) ++t;
      g->IntegrateScan(s.ranges_m, s.angle_min_rad, s.angle_increment_rad, s.max_range_m,
                       log.true_poses[t].pose_map_robot * s.pose_robot_laser());
    }
    return g;
  }();
  return *grid;
}

const OccupancyGrid& Grid(int which) { return which == 0 ? MapFileGrid() : DemoDriveGrid(); }
const char* kMapNames[] = {"map_file", "demo_drive"};

void BM_CostMapBuild(benchmark::State& state) {
  const OccupancyGrid& grid = Grid(static_cast<int>(state.range(0)));
  int cells = 0;
  for (auto _ : state) {
    const planning::CostMap costmap(grid, {});
    cells = costmap.width() * costmap.height();
    benchmark::DoNotOptimize(costmap.costs().data());
  }
  state.SetLabel(kMapNames[state.range(0)]);
  state.counters["planning_cells"] = cells;
}
BENCHMARK(BM_CostMapBuild)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_CostField(benchmark::State& state) {
  const planning::CostMap costmap(Grid(static_cast<int>(state.range(0))), {});
  int reached = 0;
  for (auto _ : state) {
    const planning::CostField field(costmap, kStart);
    reached = field.cells_reached();
    benchmark::DoNotOptimize(field.CostTo(kFarGoal));
  }
  state.SetLabel(kMapNames[state.range(0)]);
  state.counters["cells_reached"] = reached;
}
BENCHMARK(BM_CostField)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_PlanPathFar(benchmark::State& state) {
  const planning::CostMap costmap(Grid(static_cast<int>(state.range(0))), {});
  double length = 0;
  for (auto _ : state) {
    const auto path = planning::PlanPath(costmap, kStart, kFarGoal);
    length = path ? path->length_m : -1.0;
    benchmark::DoNotOptimize(length);
  }
  state.SetLabel(kMapNames[state.range(0)]);
  state.counters["length_m"] = length;
}
BENCHMARK(BM_PlanPathFar)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_SmoothPathFar(benchmark::State& state) {
  const planning::CostMap costmap(Grid(static_cast<int>(state.range(0))), {});
  const auto path = planning::PlanPath(costmap, kStart, kFarGoal);
  size_t points = 0;
  for (auto _ : state) {
    const planning::GridPath smooth = planning::SmoothPath(costmap, *path);
    points = smooth.points.size();
    benchmark::DoNotOptimize(smooth.length_m);
  }
  state.SetLabel(kMapNames[state.range(0)]);
  state.counters["raw_points"] = static_cast<double>(path->points.size());
  state.counters["smoothed_points"] = static_cast<double>(points);
}
BENCHMARK(BM_SmoothPathFar)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_FindFrontiers(benchmark::State& state) {
  const OccupancyGrid& grid = Grid(static_cast<int>(state.range(0)));
  const planning::CostMap costmap(grid, {});
  size_t clusters = 0;
  for (auto _ : state) {
    const auto frontiers = planning::FindFrontiers(grid, costmap, {});
    clusters = frontiers.size();
    benchmark::DoNotOptimize(frontiers.data());
  }
  state.SetLabel(kMapNames[state.range(0)]);
  state.counters["clusters"] = static_cast<double>(clusters);
}
BENCHMARK(BM_FindFrontiers)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// One explorer decision: cost map, cost field, frontiers, and the cost and
// length to every frontier goal.
void BM_Decision(benchmark::State& state) {
  const OccupancyGrid& grid = Grid(static_cast<int>(state.range(0)));
  size_t reachable = 0;
  for (auto _ : state) {
    const planning::CostMap costmap(grid, {});
    const planning::CostField field(costmap, kStart);
    reachable = 0;
    for (const planning::FrontierCluster& f : planning::FindFrontiers(grid, costmap, {})) {
      if (!field.Reachable(f.goal)) continue;
      ++reachable;
      benchmark::DoNotOptimize(field.CostTo(f.goal) + field.LengthTo(f.goal));
    }
  }
  state.SetLabel(kMapNames[state.range(0)]);
  state.counters["reachable_frontiers"] = static_cast<double>(reachable);
}
BENCHMARK(BM_Decision)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
