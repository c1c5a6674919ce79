// Paths on the planning cost map (costmap.h): A* to one goal, one Dijkstra
// cost field to every goal, string-pulling, and conversion to the
// PlannedPath the beliefs integrate along (estimation/belief/belief.h).
//
// The search graph: the traversable planning cells, 8-connected (a diagonal
// step needs both cells beside it traversable, so it never cuts a corner).
// A step between neighbouring cells a and b costs
//   len(a, b) * (cost(a) + cost(b)) / 2,
// the line integral of the cell cost along the straight step (half of it
// lies in each cell), so CostMap::SegmentCost measures raw and smoothed
// paths alike. A* (Hart, Nilsson, Raphael 1968, IEEE T-SSC 4(2)) uses the
// octile distance times CostMap::min_cost(), a lower bound of every step's
// cost, so it is admissible and consistent and A* returns the same optimum
// as Dijkstra (Dijkstra 1959). Both use a binary heap over flat arrays.
//
// A path runs from the exact start point through the centres of the cells
// of the search to the exact goal point. Its cost counts the parts inside
// the first and the last cell as |start - centre| * cost(first cell) and
// |centre - goal| * cost(last cell). When the start cell is not traversable
// (the robot pressed against an inflated wall, or localized a little into
// it) the search starts from the nearest traversable cell within
// start_search_radius_m instead, and the first segment, which leaves the
// lethal zone, is costed the same way.
#ifndef SIGHTLINE_EXPLORATION_PLANNING_GRID_PLANNER_H_
#define SIGHTLINE_EXPLORATION_PLANNING_GRID_PLANNER_H_

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "estimation/belief/belief.h"
#include "exploration/planning/costmap.h"

namespace sightline::planning {

struct GridPath {
  std::vector<Eigen::Vector2d> points;  // map frame; first = start, last = goal
  double length_m = 0.0;
  double cost = 0.0;  // line integral of the cell cost (see the file comment)
};

struct PlannerOptions {
  // How far from a non-traversable start to look for a traversable cell.
  double start_search_radius_m = 0.5;
  bool IsValid(std::string* why) const;
};

enum class PlanStatus {
  kSuccess,
  kStartBlocked,  // no traversable cell within start_search_radius_m of the start
  kGoalBlocked,   // the goal cell is not traversable (or outside the cost map)
  kNoPath,        // start and goal lie in different connected regions
};
const char* ToString(PlanStatus status);

// A* from 'start' to 'goal' (8-connected, unsmoothed). Throws InputError
// for invalid options or a non-finite point; 'status' (optional) says why
// there is no path.
std::optional<GridPath> PlanPath(const CostMap& costmap, const Eigen::Vector2d& start,
                                 const Eigen::Vector2d& goal, const PlannerOptions& options = {},
                                 PlanStatus* status = nullptr);

struct CostFieldOptions {
  // Cells whose cost from the start exceeds this are left unreached.
  double max_cost = std::numeric_limits<double>::infinity();
  double start_search_radius_m = 0.5;  // as PlannerOptions
  bool IsValid(std::string* why) const;
};

// One Dijkstra from the start to every reachable cell: the optimal cost,
// length and path to any goal, for evaluating many candidate goals per
// decision. Keeps a reference to 'costmap', which must outlive it. CostTo,
// LengthTo and PathTo agree with PlanPath from the same start.
class CostField {
 public:
  // Throws InputError for invalid options or a non-finite start.
  CostField(const CostMap& costmap, const Eigen::Vector2d& start,
            const CostFieldOptions& options = {});

  // False when no traversable cell lies within start_search_radius_m of
  // the start (then nothing is reachable).
  bool start_valid() const { return source_ >= 0; }
  const Eigen::Vector2d& start() const { return start_; }
  int cells_reached() const { return cells_reached_; }

  bool Reachable(const Eigen::Vector2d& p) const;
  // +inf when 'p' is not reachable.
  double CostTo(const Eigen::Vector2d& p) const;
  double LengthTo(const Eigen::Vector2d& p) const;
  // The optimal 8-connected path (unsmoothed); nullopt when unreachable.
  std::optional<GridPath> PathTo(const Eigen::Vector2d& p) const;

 private:
  int ReachedIndex(const Eigen::Vector2d& p) const;  // -1 if not reached

  const CostMap& costmap_;
  Eigen::Vector2d start_;
  int source_ = -1;
  std::vector<double> g_;        // cost from the source cell's centre, +inf: not reached
  std::vector<int32_t> parent_;  // -1 for the source and unreached cells
  int cells_reached_ = 0;
};

// String pulling: from each kept point, jumps to the farthest later point
// of 'path' that it sees (CostMap::LineOfSight: the segment touches no
// non-traversable cell) as long as the straight segment costs no more than
// the part of the path it replaces. The result keeps both end points, never
// enters a lethal cell where the input did not, and is never longer or
// costlier than the input.
GridPath SmoothPath(const CostMap& costmap, const GridPath& path);

// Poses along the path for Belief::IntegratePredictedObservations: every
// vertex of the path, plus equally spaced poses on each segment so that
// consecutive poses are at most 'spacing_m' apart. The yaw is the direction
// of travel (of the segment a pose ends), except the first pose, which keeps
// 'start_yaw_rad'. Throws InputError for a non-positive or non-finite spacing.
PlannedPath ToPlannedPath(const GridPath& path, double spacing_m, double start_yaw_rad);

}  // namespace sightline::planning

#endif  // SIGHTLINE_EXPLORATION_PLANNING_GRID_PLANNER_H_
