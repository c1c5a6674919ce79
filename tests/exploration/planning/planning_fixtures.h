// Maps for the planning tests: synthetic rooms drawn as map_server-style
// OccupancyMaps, the shipped hospital map, and their conversion into the
// occupancy grid the planner reads; plus a brute-force clearance check.
#ifndef SIGHTLINE_TESTS_EXPLORATION_PLANNING_PLANNING_FIXTURES_H_
#define SIGHTLINE_TESTS_EXPLORATION_PLANNING_PLANNING_FIXTURES_H_

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "estimation/geometry/occupancy_map.h"
#include "estimation/grid/occupancy_grid.h"
#include "frontends/io/map_server.h"
#include "frontends/io/path_file.h"
#include "frontends/io/world_file.h"
#include "frontends/sim/simulator.h"
#include "tests/support/test_support.h"

namespace sightline::planning::test {

struct Box {
  double x0, y0, x1, y1;  // m, map frame
};

// Sets every cell whose centre lies in 'box' to 'value'.
inline void Draw(OccupancyMap* map, const Box& box, int8_t value) {
  const GridGeometry& g = map->geometry();
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      const Eigen::Vector2d p = g.CellCenter({x, y});
      if (p.x() >= box.x0 && p.x() <= box.x1 && p.y() >= box.y0 && p.y() <= box.y1) {
        map->set({x, y}, value);
      }
    }
  }
}

// A width x height room at the origin: free inside, a one-cell occupied
// wall around, and 'walls' drawn occupied on top.
inline OccupancyMap Room(double width_m, double height_m, const std::vector<Box>& walls = {},
                         double resolution_m = 0.05) {
  GridGeometry g;
  g.resolution_m = resolution_m;
  g.width = static_cast<int>(std::lround(width_m / resolution_m));
  g.height = static_cast<int>(std::lround(height_m / resolution_m));
  OccupancyMap map(g, 100);
  Draw(&map, {resolution_m, resolution_m, width_m - resolution_m, height_m - resolution_m}, 0);
  for (const Box& b : walls) Draw(&map, b, 100);
  return map;
}

// The map's known cells written into an occupancy grid of the same
// resolution (free at the lower log-odds clamp, occupied at the upper);
// unknown cells stay unwritten.
inline grid::OccupancyGrid ToGrid(const OccupancyMap& map) {
  grid::GridOptions options;
  options.resolution_m = map.resolution_m();
  grid::OccupancyGrid grid(options);
  for (int y = 0; y < map.height(); ++y) {
    for (int x = 0; x < map.width(); ++x) {
      const CellIndex c{x, y};
      if (map.at(c) == OccupancyMap::kUnknown) continue;
      const float delta = map.IsOccupied(c) ? options.log_odds_max : options.log_odds_min;
      grid.AddLogOdds(grid.WorldToCell(map.geometry().CellCenter(c)), delta);
    }
  }
  return grid;
}

// The AWS hospital floor plan (data/maps/hospital), 26.55 m x 58.2 m.
inline OccupancyMap HospitalMap() {
  return io::ReadMapServer(sightline::testing::DataPath("maps/hospital/hospital_trinary.yaml")).map;
}

// A shipped world (data/worlds/NAME) without its cameras.
inline World LoadWorld(const std::string& name) {
  World world = io::ReadWorldFile(sightline::testing::DataPath("worlds/" + name + "/world.yaml"));
  world.cameras.clear();
  return world;
}

// The map a robot with perfect localization builds on the world's demo
// drive: every scan of the simulated run integrated at its true pose.
inline grid::OccupancyGrid GridFromDemoDrive(const World& world, const std::string& name,
                                             uint64_t seed = 1) {
  sim::SimulatorOptions options;
  options.simulate_cameras = false;
  sim::Simulator sim(world, options, seed);
  sim.DrivePath(
      io::ReadPathFile(sightline::testing::DataPath("worlds/" + name + "/demo_path.txt")));
  const RunLog& log = sim.log();
  grid::OccupancyGrid grid{grid::GridOptions{}};
  size_t t = 0;
  for (const LaserScan& s : log.scans) {
    while (t + 1 < log.true_poses.size() && log.true_poses[t + 1].time_s <= s.time_s) ++t;
    grid.IntegrateScan(s.ranges_m, s.angle_min_rad, s.angle_increment_rad, s.max_range_m,
                       log.true_poses[t].pose_map_robot * s.pose_robot_laser());
  }
  return grid;
}

// Brute force: the distance from 'p' to the nearest closed square of an
// occupied grid cell, or 'max_m' when there is none that close.
inline double DistanceToOccupied(const grid::OccupancyGrid& grid, const Eigen::Vector2d& p,
                                 double max_m) {
  const double res = grid.resolution_m();
  const CellIndex lo = grid.WorldToCell(p - Eigen::Vector2d(max_m, max_m));
  const CellIndex hi = grid.WorldToCell(p + Eigen::Vector2d(max_m, max_m));
  double best = max_m;
  for (int y = lo.y; y <= hi.y; ++y) {
    for (int x = lo.x; x <= hi.x; ++x) {
      if (!grid.IsOccupied({x, y})) continue;
      const Eigen::Vector2d box_lo = res * Eigen::Vector2d(x, y);
      const Eigen::Vector2d nearest =
          p.cwiseMax(box_lo).cwiseMin(box_lo + Eigen::Vector2d(res, res));
      best = std::min(best, (p - nearest).norm());
    }
  }
  return best;
}

}  // namespace sightline::planning::test

#endif  // SIGHTLINE_TESTS_EXPLORATION_PLANNING_PLANNING_FIXTURES_H_
