// Frontiers: the boundary between explored free space and unexplored space,
// where driving reveals new map (Yamauchi 1997, "A frontier-based approach
// for autonomous exploration", CIRA).
//
// A frontier cell is a known, free map cell (OccupancyGrid::IsFree) with at
// least one of its four neighbours unknown (never observed). Frontier cells
// are found on the full-resolution occupancy grid, not the planning grid:
// a planning cell counts as free as soon as one map cell under it is known,
// so planning-grid frontiers sit up to a planning cell inside unknown space
// and their lengths are quantized to planning cells, while the
// known/unknown boundary of the map itself is what the beliefs will observe.
// Cells are clustered by 8-connectivity; a cluster's size is its number of
// cells times the map resolution (its frontier length, as explore_lite
// measures it: Hörner 2016, m-explore), and clusters below
// min_cluster_size_m are dropped (isolated unknown cells between beams far
// from the robot are not worth a trip).
//
// Goal of a cluster: the frontier cell closest to the cluster's centroid
// among those the robot centre may occupy (CostMap::Traversable); if none
// is, the traversable planning cell within robot radius +
// goal_search_margin_m nearest to one of the frontier cells closest to the
// centroid, whose straight line to that frontier cell crosses no occupied
// map cell (a band of free cells left behind a wall by pose noise is not a
// frontier the robot can look into from the other side); if there is none
// either (a frontier seen through a gap the robot does not fit, or behind a
// wall), the cluster is dropped. Reachability from the robot is the caller's question
// (CostField::Reachable).
#ifndef SIGHTLINE_EXPLORATION_PLANNING_FRONTIERS_H_
#define SIGHTLINE_EXPLORATION_PLANNING_FRONTIERS_H_

#include <Eigen/Core>
#include <string>
#include <vector>

#include "estimation/grid/occupancy_grid.h"
#include "exploration/planning/costmap.h"

namespace sightline::planning {

struct FrontierOptions {
  double min_cluster_size_m = 0.5;
  double goal_search_margin_m = 0.3;
  bool IsValid(std::string* why) const;
};

struct FrontierCluster {
  int id = 0;                          // index in FindFrontiers' result
  std::vector<Eigen::Vector2d> cells;  // centres of the frontier map cells
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  Eigen::Vector2d goal = Eigen::Vector2d::Zero();  // traversable, see the file comment
  double size_m = 0.0;
};

// Yamauchi's frontier cell (file comment), on the map's own cells.
bool IsFrontierCell(const grid::OccupancyGrid& grid, const CellIndex& cell);

// The frontier clusters of 'grid' with goals on 'costmap' (built from the
// same grid), in scan order (rows from the bottom, cells left to right) of
// their first cell. Throws InputError for invalid options; an empty grid has
// no frontiers.
std::vector<FrontierCluster> FindFrontiers(const grid::OccupancyGrid& grid, const CostMap& costmap,
                                           const FrontierOptions& options = {});

}  // namespace sightline::planning

#endif  // SIGHTLINE_EXPLORATION_PLANNING_FRONTIERS_H_
