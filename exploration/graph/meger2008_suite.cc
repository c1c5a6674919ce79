#include "exploration/graph/meger2008_suite.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "estimation/geometry/error.h"
#include "estimation/geometry/random.h"

namespace sightline::exploration {

namespace {

std::shared_ptr<const GraphWorld> MakeWorld(const Meger2008Options& options,
                                            const Meger2008Task& task, const HospitalMap* hospital,
                                            uint64_t* seed) {
  GraphWorldOptions w = options.world;
  w.kind = InstanceKind(task.instance);
  w.num_nodes = task.size;
  *seed = WorldSeed(options.instance_seeds[static_cast<size_t>(task.instance)], task.size);
  return std::make_shared<const GraphWorld>(GenerateGraphWorld(w, *seed, hospital));
}

// Fig. 6: initialization by return-to-nearest, then one A* route per alpha
// from the robot's node to a fixed new node, each driven from the same state.
std::vector<SinglePathRow> RunSinglePath(const Meger2008Options& options, const Meger2008Task& task,
                                         std::shared_ptr<const GraphWorld> world,
                                         uint64_t world_seed) {
  const int n = world->graph.size();
  const int known =
      std::clamp(static_cast<int>(std::ceil(options.init_fraction * n)), std::min(2, n - 1), n - 1);
  GraphTrial trial(world, TrialSeed(world_seed));
  {
    std::unique_ptr<GraphStrategy> init = MakeReturnToNearest();
    RunStrategy(init.get(), &trial, known);
  }
  const int start = trial.current_node();
  // The goal: of the new nodes one edge from the known graph, the one
  // farthest from the robot through it (routes with room for a choice).
  int goal = -1;
  double goal_distance = -1.0;
  for (int v = 0; v < n; ++v) {
    if (trial.visited()[static_cast<size_t>(v)]) continue;
    std::vector<bool> allowed = trial.visited();
    allowed[static_cast<size_t>(v)] = true;
    const double d = ShortestLengths(world->graph, start, allowed)[static_cast<size_t>(v)];
    if (std::isfinite(d) && d > goal_distance) {
      goal_distance = d;
      goal = v;
    }
  }
  if (goal < 0)
    throw InputError("single-path experiment: no unexplored node next to the known graph");
  MegerSearchOptions search = options.search;
  search.allowed_nodes = trial.visited();
  search.allowed_nodes[static_cast<size_t>(goal)] = true;
  const MegerCostOptions base = MegerNormalizers(trial, search.allowed_nodes, 1.0);
  const EkfRouteUncertainty initial(trial.ekf());

  std::vector<SinglePathRow> rows;
  for (const double alpha : options.alphas) {
    MegerCostOptions cost = base;
    cost.alpha = alpha;
    const Route route = MegerAStar(world->graph, start, goal, initial, cost, search);
    GraphTrial driven = trial;
    driven.DriveRoute(route.nodes);
    SinglePathRow row;
    row.size = task.size;
    row.instance = task.instance;
    row.world_seed = world_seed;
    row.kind = world->kind;
    row.alpha = alpha;
    row.start = start;
    row.goal = goal;
    row.known_nodes = trial.num_visited();
    row.route = route.nodes;
    row.distance_m = route.length_m;
    row.shortest_distance_m = goal_distance;
    row.planned_final_trace = route.final_trace;
    row.final_robot_trace = driven.RobotTrace();
    row.final_map_sqrt_trace = driven.MapSqrtTrace();
    row.expansions = route.expansions;
    row.traversals = route.traversals;
    row.termination = route.termination;
    rows.push_back(row);
  }
  return rows;
}

}  // namespace

std::vector<uint64_t> Meger2008Options::DefaultInstanceSeeds(int instances) {
  std::vector<uint64_t> seeds;
  for (int i = 1; i <= instances; ++i) seeds.push_back(static_cast<uint64_t>(i));
  return seeds;
}

MegerSearchOptions Meger2008Options::DefaultSearch() {
  MegerSearchOptions s;
  s.max_routes_per_node = 2;
  s.max_traversals = 400;
  return s;
}

bool Meger2008Options::IsValid(std::string* why) const {
  auto fail = [&](const std::string& s) {
    if (why != nullptr) *why = s;
    return false;
  };
  if (sizes.empty()) return fail("no graph sizes");
  for (int s : sizes) {
    if (s < 3) return fail("graph sizes must be >= 3 (" + std::to_string(s) + ")");
  }
  if (instance_seeds.empty()) return fail("no instances");
  for (double a : alphas) {
    if (!(a >= 0.0 && a <= 1.0)) return fail("alphas must be in [0, 1]");
  }
  if (!(exploration_alpha >= 0.0 && exploration_alpha <= 1.0)) {
    return fail("exploration_alpha must be in [0, 1]");
  }
  if (!(init_fraction > 0.0 && init_fraction < 1.0)) return fail("init_fraction must be in (0, 1)");
  if (!search.IsValid(why)) return false;
  GraphWorldOptions w = world;
  w.num_nodes = sizes.front();
  return w.IsValid(why);
}

const char* ExperimentName(Meger2008Experiment experiment) {
  switch (experiment) {
    case Meger2008Experiment::kSinglePath:
      return "single-path";
    case Meger2008Experiment::kDfs:
      return "dfs";
    case Meger2008Experiment::kReturnToOrigin:
      return "return-to-origin";
    case Meger2008Experiment::kReturnToNearest:
      return "return-to-nearest";
    case Meger2008Experiment::kAStar:
      return "astar";
  }
  return "?";
}

std::vector<Meger2008Experiment> ExplorationExperiments() {
  return {Meger2008Experiment::kDfs, Meger2008Experiment::kReturnToOrigin,
          Meger2008Experiment::kReturnToNearest, Meger2008Experiment::kAStar};
}

std::vector<Meger2008Task> Meger2008Tasks(const Meger2008Options& options) {
  std::vector<Meger2008Task> tasks;
  for (int size : options.sizes) {
    for (int i = 0; i < static_cast<int>(options.instance_seeds.size()); ++i) {
      tasks.push_back({size, i, Meger2008Experiment::kSinglePath});
      for (Meger2008Experiment e : ExplorationExperiments()) tasks.push_back({size, i, e});
    }
  }
  return tasks;
}

GraphKind InstanceKind(int instance) {
  static constexpr GraphKind kKinds[] = {GraphKind::kComplete, GraphKind::kDelaunay,
                                         GraphKind::kHospital};
  return kKinds[instance % 3];
}

uint64_t WorldSeed(uint64_t instance_seed, int size) {
  return MixSeed(MixSeed(instance_seed) ^ static_cast<uint64_t>(size));
}

uint64_t TrialSeed(uint64_t world_seed) { return MixSeed(world_seed ^ 0x7269616c5eedULL); }

Meger2008TaskResult RunMeger2008Task(const Meger2008Options& options, const Meger2008Task& task,
                                     const HospitalMap* hospital) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("meger2008 suite: " + why);
  uint64_t world_seed = 0;
  const std::shared_ptr<const GraphWorld> world = MakeWorld(options, task, hospital, &world_seed);
  Meger2008TaskResult out;
  if (task.experiment == Meger2008Experiment::kSinglePath) {
    out.single_path = RunSinglePath(options, task, world, world_seed);
    return out;
  }
  GraphTrial trial(world, TrialSeed(world_seed));
  const std::unique_ptr<GraphStrategy> strategy =
      MakeGraphStrategy(ExperimentName(task.experiment), options.exploration_alpha, options.search);
  RunStrategy(strategy.get(), &trial);
  ExplorationRow row;
  row.size = task.size;
  row.instance = task.instance;
  row.world_seed = world_seed;
  row.kind = world->kind;
  row.strategy = strategy->Name();
  row.result = trial.Result();
  row.stats = strategy->stats();
  out.exploration.push_back(std::move(row));
  return out;
}

}  // namespace sightline::exploration
