// Exploration strategies on graph worlds (Meger et al. 2008, Sec. III and
// V-D). Exploring a camera graph alternates two steps: choose the next node
// to visit, and plan the route to it through the known graph (the visited
// nodes and the edges between them, plus the edge into the new node).
//   dfs               depth-first: always into unexplored territory, the
//                     nearest unvisited neighbour first, backtracking along
//                     the depth-first tree; never relocalizes on purpose.
//   return-to-origin  breadth-first order; after each new camera, back to
//                     the first camera (the best mapped one).
//   return-to-nearest breadth-first order; after each new camera, to the
//                     nearest previously explored one.
//   astar             breadth-first order; the route to each new node by
//                     Meger's A* (meger_astar.h) over the known graph: the
//                     relocalization and the approach in one plan.
// The breadth-first order is the same for the last three, as in the paper
// ("the same breadth-first exploration ordering was used for each method"):
// hops from the origin, neighbours nearest first. Routes other than A*'s
// are shortest routes through the known graph. Every strategy stops when the
// robot reaches the last unvisited node.
#ifndef SIGHTLINE_EXPLORATION_GRAPH_STRATEGIES_H_
#define SIGHTLINE_EXPLORATION_GRAPH_STRATEGIES_H_

#include <memory>
#include <string>
#include <vector>

#include "exploration/graph/graph_trial.h"
#include "exploration/graph/meger_astar.h"

namespace sightline::exploration {

// Breadth-first order of the nodes from 'origin' (neighbours in the order of
// the graph's edge lists).
std::vector<int> BreadthFirstOrder(const PlaceGraph& graph, int origin);

// Meger's normalizers for a search through 'allowed' (meger_astar.h): the
// longest shortest route between two allowed nodes, and the robot's trace
// now plus what odometry alone would add over that distance, driven in the
// graph's mean edge length.
MegerCostOptions MegerNormalizers(const GraphTrial& trial, const std::vector<bool>& allowed,
                                  double alpha);

struct StrategyStats {
  int planner_calls = 0;
  int expansions = 0;
  int traversals = 0;
  int budget_exhausted = 0;  // searches that hit max_traversals
};

class GraphStrategy {
 public:
  virtual ~GraphStrategy() = default;
  virtual std::string Name() const = 0;
  // The next route to drive, starting at trial.current_node(); empty when
  // the exploration is complete.
  virtual std::vector<int> NextRoute(const GraphTrial& trial) = 0;
  virtual StrategyStats stats() const { return {}; }
};

std::unique_ptr<GraphStrategy> MakeDepthFirst();
std::unique_ptr<GraphStrategy> MakeReturnToOrigin();
std::unique_ptr<GraphStrategy> MakeReturnToNearest();
std::unique_ptr<GraphStrategy> MakeMegerAStarStrategy(double alpha,
                                                      const MegerSearchOptions& search);
// By name: dfs, return-to-origin, return-to-nearest, astar (alpha, search
// for astar). Throws InputError for an unknown name.
std::unique_ptr<GraphStrategy> MakeGraphStrategy(const std::string& name, double alpha,
                                                 const MegerSearchOptions& search);

// Drives 'strategy' until it is done, or until 'stop_after_visited' nodes
// are visited (0: no limit) and the strategy's current route is finished.
// Throws InputError when a strategy returns a route that does not start at
// the robot or drives more than 'max_routes' routes.
void RunStrategy(GraphStrategy* strategy, GraphTrial* trial, int stop_after_visited = 0,
                 int max_routes = 100000);

}  // namespace sightline::exploration

#endif  // SIGHTLINE_EXPLORATION_GRAPH_STRATEGIES_H_
