// The experiments of Meger, Rekleitis & Dudek 2008, Sec. V-C and V-D, on
// seeded graph worlds (graph_world.h), as tasks the report command runs in
// parallel and shards across machines:
//   single-path (Fig. 6): return-to-nearest explores part of the network to
//     initialize cameras; then A* for each alpha plans from the robot's node
//     to one fixed new node, and the route is driven: its distance and the
//     robot's uncertainty on arrival;
//   global exploration (Fig. 7): dfs, return-to-origin, return-to-nearest and
//     astar explore the whole network: total distance, the map's final
//     sqrt(trace) and the camera errors.
// Each task depends only on its (size, instance seed), never on the order or
// the thread it runs in.
#ifndef SIGHTLINE_EXPLORATION_GRAPH_MEGER2008_SUITE_H_
#define SIGHTLINE_EXPLORATION_GRAPH_MEGER2008_SUITE_H_

#include <cstdint>
#include <string>
#include <vector>

#include "exploration/graph/graph_trial.h"
#include "exploration/graph/graph_world.h"
#include "exploration/graph/meger_astar.h"
#include "exploration/graph/strategies.h"

namespace sightline::exploration {

struct Meger2008Options {
  std::vector<int> sizes{5, 10, 15, 20, 25, 30, 35};  // landmarks (camera nodes)
  // One world per instance and size; instance i is a complete, Delaunay or
  // hospital graph for i % 3 = 0, 1, 2 (the paper's "mixture of the graph
  // types").
  std::vector<uint64_t> instance_seeds = DefaultInstanceSeeds(20);
  std::vector<double> alphas{0.1, 0.5, 0.9, 1.0};  // Fig. 6
  // The paper does not give the alpha of its global A*; the middle one.
  double exploration_alpha = 0.5;
  // Single path: nodes return-to-nearest explores first (a fraction of the
  // network, at least two; at least one node stays unexplored).
  double init_fraction = 0.5;
  GraphWorldOptions world;  // kind and num_nodes are set per task
  // A* search bounds for both experiments (see meger_astar.h).
  MegerSearchOptions search = DefaultSearch();
  bool IsValid(std::string* why) const;

  static std::vector<uint64_t> DefaultInstanceSeeds(int instances);
  static MegerSearchOptions DefaultSearch();
};

enum class Meger2008Experiment { kSinglePath, kDfs, kReturnToOrigin, kReturnToNearest, kAStar };
const char* ExperimentName(Meger2008Experiment experiment);
// The strategies of the global exploration, in report order.
std::vector<Meger2008Experiment> ExplorationExperiments();

struct Meger2008Task {
  int size = 0;
  int instance = 0;  // index into instance_seeds
  Meger2008Experiment experiment = Meger2008Experiment::kSinglePath;
};
// Every task of the suite, in canonical order (size, instance, experiment).
std::vector<Meger2008Task> Meger2008Tasks(const Meger2008Options& options);

GraphKind InstanceKind(int instance);
uint64_t WorldSeed(uint64_t instance_seed, int size);
uint64_t TrialSeed(uint64_t world_seed);

struct SinglePathRow {
  int size = 0;
  int instance = 0;
  uint64_t world_seed = 0;
  GraphKind kind = GraphKind::kComplete;
  double alpha = 0.0;
  int start = -1, goal = -1;
  int known_nodes = 0;  // explored by the initialization
  std::vector<int> route;
  double distance_m = 0.0;
  double shortest_distance_m = 0.0;
  double planned_final_trace = 0.0;  // the planner's prediction
  double final_robot_trace = 0.0;    // the EKF's, after driving the route
  double final_map_sqrt_trace = 0.0;
  int expansions = 0;
  int traversals = 0;
  RouteTermination termination = RouteTermination::kUnreachable;
};

struct ExplorationRow {
  int size = 0;
  int instance = 0;
  uint64_t world_seed = 0;
  GraphKind kind = GraphKind::kComplete;
  std::string strategy;
  TrialResult result;
  StrategyStats stats;
};

struct Meger2008TaskResult {
  std::vector<SinglePathRow> single_path;  // one per alpha
  std::vector<ExplorationRow> exploration;
};

// 'hospital' is needed for the hospital instances (InstanceKind == kHospital).
Meger2008TaskResult RunMeger2008Task(const Meger2008Options& options, const Meger2008Task& task,
                                     const HospitalMap* hospital);

}  // namespace sightline::exploration

#endif  // SIGHTLINE_EXPLORATION_GRAPH_MEGER2008_SUITE_H_
