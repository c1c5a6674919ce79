// The planning cost map: an occupancy grid (estimation/grid) resampled to a
// coarser planning grid whose cells say where the centre of a disc-shaped
// robot may go and what it costs per metre to go there.
//
// Planning cells: each covers k x k map cells, k = round(resolution_m / map
// resolution) >= 1 (so the effective resolution is k map cells; resolution()
// says it), aligned to multiples of k in the grid's global cell indices so
// that maps rebuilt as the grid grows agree cell for cell. A planning cell is
// occupied when any map cell it covers is occupied, unknown when all are
// unknown, otherwise free. It covers the grid's known bounds plus margin_m.
//
// Lethal cells (robot inflation): a cell is lethal when some occupied map
// cell lies closer than robot_radius_m to any point of it, the distance
// being the Euclidean distance between the two closed cell squares. So a
// robot centre anywhere inside a non-lethal cell keeps its disc off every
// occupied map cell, and a path made of segments that cross only non-lethal
// cells is safe along its whole length (the same disc-versus-cell-square test
// the simulator applies, frontends/sim/simulator.cc). The distances come from
// an exact separable Euclidean distance transform (Felzenszwalb &
// Huttenlocher 2012, "Distance transforms of sampled functions", Theory of
// Computing 8), evaluated square-to-square (see costmap.cc), never from a
// chamfer approximation. Unknown cells are not obstacles here: a frontier,
// the goal of exploration, always borders unknown space; whether the robot
// centre may enter unknown cells is unknown_is_traversable.
//
// Traversal cost of a non-lethal cell, per metre (>= 1, so cost is "metres
// of free travel"):
//   cost = 1 + occupancy_cost_weight * p_occ + inflation(d)
// with p_occ the highest occupancy probability of the known map cells it
// covers (0.5 for an unknown cell) and d its clearance. inflation() is the
// exponential decay of the ROS costmap_2d inflation layer (Lu, Hershberger,
// Smart 2014, "Layered costmaps for context-sensitive navigation", IROS;
// costmap_2d InflationLayer::computeCost: 252 * exp(-cost_scaling_factor *
// (d - inscribed_radius))), shifted so that it reaches 0 at the end of the
// inflation margin instead of jumping there:
//   inflation(d) = w_inf * (exp(-a (d - r)) - exp(-a m)) / (1 - exp(-a m))
// for r <= d < r + m (w_inf = inflation_cost_weight, a =
// inflation_decay_per_m, r = robot_radius_m, m = inflation_radius_m), else 0.
// The outermost ring of planning cells is never traversable, so searches
// need no bounds checks.
#ifndef SIGHTLINE_EXPLORATION_PLANNING_COSTMAP_H_
#define SIGHTLINE_EXPLORATION_PLANNING_COSTMAP_H_

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "estimation/geometry/occupancy_map.h"
#include "estimation/grid/occupancy_grid.h"

namespace sightline::planning {

struct CostMapOptions {
  // Planning cell size; rounded to a whole number of map cells.
  double resolution_m = 0.1;
  double robot_radius_m = 0.25;
  // Planning area beyond the grid's known bounds, on every side.
  double margin_m = 1.0;
  // cost = 1 + occupancy_cost_weight * p_occ + inflation (file comment).
  double occupancy_cost_weight = 1.0;
  // Inflation beyond the robot radius: the extra cost at the robot radius,
  // its decay rate (ROS's cost_scaling_factor, default 10 there) and the
  // width of the band over which it falls to 0.
  double inflation_cost_weight = 5.0;
  double inflation_decay_per_m = 5.0;
  double inflation_radius_m = 0.5;
  // Whether the robot centre may enter unknown cells (cost as p_occ = 0.5).
  bool unknown_is_traversable = false;
  // Inflate never-observed map cells like occupied ones (Clearance() then
  // measures the distance to walls and unknown space).
  bool inflate_unknown = false;

  bool IsValid(std::string* why) const;
};

class CostMap {
 public:
  enum class CellClass : uint8_t { kUnknown = 0, kFree = 1, kOccupied = 2 };

  // Throws InputError when the options are invalid or the grid has no known
  // cell (nothing to plan on).
  CostMap(const grid::OccupancyGrid& grid, const CostMapOptions& options);

  const CostMapOptions& options() const { return options_; }
  // Placement of the planning grid (origin, effective resolution, size).
  const GridGeometry& geometry() const { return geometry_; }
  double resolution_m() const { return geometry_.resolution_m; }
  int width() const { return geometry_.width; }
  int height() const { return geometry_.height; }
  int map_cells_per_cell() const { return cells_per_cell_; }

  bool Contains(const CellIndex& c) const { return geometry_.Contains(c); }
  CellIndex WorldToCell(const Eigen::Vector2d& p) const { return geometry_.WorldToCell(p); }
  Eigen::Vector2d CellCenter(const CellIndex& c) const { return geometry_.CellCenter(c); }
  // Row-major index of a cell inside the map; Cell() inverts it.
  int Index(const CellIndex& c) const { return c.y * geometry_.width + c.x; }
  CellIndex Cell(int index) const { return {index % geometry_.width, index / geometry_.width}; }

  // Outside the map: unknown, infinite clearance, not traversable.
  CellClass Class(const CellIndex& c) const {
    return Contains(c) ? static_cast<CellClass>(class_[Index(c)]) : CellClass::kUnknown;
  }
  // Distance from the cell's square to the nearest occupied map cell's
  // square, m (+inf when the grid has no occupied cell).
  double Clearance(const CellIndex& c) const {
    return Contains(c) ? clearance_m_[Index(c)] : std::numeric_limits<double>::infinity();
  }
  bool IsLethal(const CellIndex& c) const { return Clearance(c) < options_.robot_radius_m; }
  // Cost per metre; +inf for cells the robot centre may not enter.
  double Cost(const CellIndex& c) const {
    return Contains(c) ? cost_[Index(c)] : std::numeric_limits<double>::infinity();
  }
  double Cost(const Eigen::Vector2d& p) const { return Cost(WorldToCell(p)); }
  bool Traversable(const CellIndex& c) const { return Cost(c) < kInfinity; }
  bool Traversable(const Eigen::Vector2d& p) const { return Traversable(WorldToCell(p)); }
  // Lowest cost of a traversable cell (scales the A* heuristic); 1 if none.
  double min_cost() const { return min_cost_; }
  // Row-major per-cell costs (+inf: not traversable), for the searches.
  const std::vector<float>& costs() const { return cost_; }

  // Line integral of the cost along the segment (metres times cost per
  // metre), +inf when it touches a cell that is not traversable (touching a
  // cell corner counts, so the check errs on the safe side).
  double SegmentCost(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const;
  bool LineOfSight(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
    return SegmentCost(a, b) < kInfinity;
  }
  // The traversable cell whose centre is nearest to 'p', among those within
  // 'radius_m' of it; nullopt when there is none.
  std::optional<CellIndex> NearestTraversable(const Eigen::Vector2d& p, double radius_m) const;

 private:
  static constexpr float kInfinity = std::numeric_limits<float>::infinity();

  CostMapOptions options_;
  GridGeometry geometry_;
  int cells_per_cell_ = 1;
  std::vector<uint8_t> class_;      // CellClass
  std::vector<float> clearance_m_;  // square-to-square, m
  std::vector<float> cost_;         // per metre, +inf: not traversable
  double min_cost_ = 1.0;
};

}  // namespace sightline::planning

#endif  // SIGHTLINE_EXPLORATION_PLANNING_COSTMAP_H_
