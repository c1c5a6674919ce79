#include "exploration/planning/frontiers.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <utility>

#include "estimation/geometry/error.h"

namespace sightline::planning {

bool FrontierOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& s) {
    if (why != nullptr) *why = s;
    return false;
  };
  if (!(min_cluster_size_m >= 0.0) || !std::isfinite(min_cluster_size_m)) {
    return fail("min_cluster_size_m must be >= 0 and finite");
  }
  if (!(goal_search_margin_m >= 0.0) || !std::isfinite(goal_search_margin_m)) {
    return fail("goal_search_margin_m must be >= 0 and finite");
  }
  return true;
}

bool IsFrontierCell(const grid::OccupancyGrid& grid, const CellIndex& c) {
  // Known and not occupied, next to a cell never observed. Not 'free': a cell
  // seen once at the edge of the laser's reach (one miss leaves p = 0.4) is
  // not yet free, and requiring free cells would hide the frontier behind a
  // band of such cells wherever the robot stopped (Yamauchi 1997 classifies
  // open vs unknown; 'open' here is anything observed and not a wall).
  if (!grid.IsKnown(c) || grid.IsOccupied(c)) return false;
  return !grid.IsKnown({c.x + 1, c.y}) || !grid.IsKnown({c.x - 1, c.y}) ||
         !grid.IsKnown({c.x, c.y + 1}) || !grid.IsKnown({c.x, c.y - 1});
}

namespace {

// True when no occupied map cell lies on the segment (end cells included).
bool OpenSegment(const grid::OccupancyGrid& grid, const Eigen::Vector2d& a,
                 const Eigen::Vector2d& b) {
  GridGeometry g;  // the grid's infinite raster: origin 0 (OccupancyGrid::WorldToCell)
  g.resolution_m = grid.resolution_m();
  bool open = true;
  TraverseSegment(g, a, b, [&](const CellIndex& c) {
    open = !grid.IsOccupied(c);
    return open;
  });
  return open;
}

// Goal of a cluster none of whose cells the robot may occupy: the
// traversable planning cell nearest to one of the cluster's cells, tried in
// order of their distance to the centroid, whose straight
// line to that cell crosses no wall of the map. Without that check a band of
// free cells that pose noise left behind a wall (beam end points a cell or
// two past a wall seen at a grazing angle) or inside an obstacle's unknown
// interior gets a goal on the near side of the wall, from where the unknown
// cells behind it can never be seen: the robot visited such "frontiers"
// again and again (hospital runs, session 5). Only the nearest traversable
// cell of each of the kMaxTries cells nearest the centroid is tried, so a
// long cluster seen only near one end, or one whose nearest traversable
// cell lies across the wall while a farther one on the open side would see
// it, is dropped too.
bool SeenFromNearby(const grid::OccupancyGrid& grid, const CostMap& costmap,
                    const Eigen::Vector2d& centroid, const std::vector<Eigen::Vector2d>& cells,
                    double search_radius, Eigen::Vector2d* goal) {
  constexpr size_t kMaxTries = 16;  // bounds the cost on long clusters
  std::vector<Eigen::Vector2d> order = cells;
  const size_t n = std::min(order.size(), kMaxTries);
  std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(n), order.end(),
                    [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
                      return (a - centroid).squaredNorm() < (b - centroid).squaredNorm();
                    });
  order.resize(n);
  for (const Eigen::Vector2d& p : order) {
    const std::optional<CellIndex> near = costmap.NearestTraversable(p, search_radius);
    if (!near) continue;
    const Eigen::Vector2d g = costmap.CellCenter(*near);
    if (!OpenSegment(grid, g, p)) continue;
    *goal = g;
    return true;
  }
  return false;
}

}  // namespace

std::vector<FrontierCluster> FindFrontiers(const grid::OccupancyGrid& grid, const CostMap& costmap,
                                           const FrontierOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("frontier options: " + why);
  std::vector<FrontierCluster> clusters;
  CellIndex lo, hi;
  if (!grid.Bounds(&lo, &hi)) return clusters;
  // Frontier cells are known, so they lie inside the known bounds; the
  // raster has a one-cell unmarked border so the flood fill needs no checks.
  const int w = hi.x - lo.x + 3, h = hi.y - lo.y + 3;
  enum : uint8_t { kNone = 0, kFrontier = 1, kVisited = 2 };
  std::vector<uint8_t> mark(static_cast<size_t>(w) * h, kNone);
  for (int y = lo.y; y <= hi.y; ++y) {
    for (int x = lo.x; x <= hi.x; ++x) {
      if (IsFrontierCell(grid, {x, y})) mark[(y - lo.y + 1) * w + (x - lo.x + 1)] = kFrontier;
    }
  }
  const double res = grid.resolution_m();
  const double search_radius = costmap.options().robot_radius_m + options.goal_search_margin_m;
  const int neighbours[8] = {1, -1, w, -w, w + 1, w - 1, -w + 1, -w - 1};
  std::vector<int> stack;
  std::vector<CellIndex> cells;
  for (size_t seed = 0; seed < mark.size(); ++seed) {
    if (mark[seed] != kFrontier) continue;
    // Flood fill of the 8-connected cluster.
    cells.clear();
    stack.assign(1, static_cast<int>(seed));
    mark[seed] = kVisited;
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      cells.push_back({i % w + lo.x - 1, i / w + lo.y - 1});
      for (int d : neighbours) {
        if (mark[i + d] != kFrontier) continue;
        mark[i + d] = kVisited;
        stack.push_back(i + d);
      }
    }
    const double size_m = cells.size() * res;
    if (size_m < options.min_cluster_size_m) continue;
    FrontierCluster cluster;
    cluster.size_m = size_m;
    for (const CellIndex& c : cells) {
      cluster.cells.push_back(grid.CellCenter(c));
      cluster.centroid += cluster.cells.back();
    }
    cluster.centroid /= static_cast<double>(cells.size());
    // Goal: the traversable frontier cell nearest the centroid, else one
    // seen from nearby (SeenFromNearby).
    double best_traversable = std::numeric_limits<double>::infinity();
    bool found = false;
    for (const Eigen::Vector2d& p : cluster.cells) {
      const double d2 = (p - cluster.centroid).squaredNorm();
      if (d2 < best_traversable && costmap.Traversable(p)) {
        best_traversable = d2;
        cluster.goal = p;
        found = true;
      }
    }
    if (!found && !SeenFromNearby(grid, costmap, cluster.centroid, cluster.cells, search_radius,
                                  &cluster.goal)) {
      continue;
    }
    cluster.id = static_cast<int>(clusters.size());
    clusters.push_back(std::move(cluster));
  }
  return clusters;
}

}  // namespace sightline::planning
