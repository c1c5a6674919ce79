#include "exploration/graph/strategies.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>

#include "estimation/geometry/error.h"

namespace sightline::exploration {

namespace {

// The known graph plus one more node.
std::vector<bool> KnownPlus(const GraphTrial& trial, int extra) {
  std::vector<bool> allowed = trial.visited();
  if (extra >= 0) allowed[static_cast<size_t>(extra)] = true;
  return allowed;
}

// What odometry alone adds to the robot's trace over 'distance_m' driven
// straight in steps of 'step_m': a filter without cameras, from the start
// prior.
double OdometryTraceGrowth(const camnet::CameraNetworkEkfOptions& options,
                           const TargetModel& target, double distance_m, double step_m) {
  camnet::CameraNetworkEkf ekf(options, target, {}, Pose2());
  const double before = ekf.robot_covariance().trace();
  const int steps = std::max(1, static_cast<int>(std::ceil(distance_m / step_m)));
  for (int i = 0; i < steps; ++i) {
    ekf.Predict(Pose2(i * distance_m / steps, 0.0, 0.0),
                Pose2((i + 1) * distance_m / steps, 0.0, 0.0));
  }
  return ekf.robot_covariance().trace() - before;
}

// The unvisited nodes in breadth-first order, next first.
class BreadthFirstTargets {
 public:
  int Next(const GraphTrial& trial) {
    if (order_.empty()) order_ = BreadthFirstOrder(trial.graph(), 0);
    while (next_ < order_.size() && trial.visited()[static_cast<size_t>(order_[next_])]) ++next_;
    return next_ < order_.size() ? order_[next_] : -1;
  }

 private:
  std::vector<int> order_;
  size_t next_ = 0;
};

std::vector<int> ShortestThroughKnown(const GraphTrial& trial, int goal) {
  const Route r = ShortestRoute(trial.graph(), trial.current_node(), goal, KnownPlus(trial, goal));
  if (!r.found) {
    throw InputError("graph exploration: node " + std::to_string(goal) +
                     " cannot be reached through the known graph");
  }
  return r.nodes;
}

class DepthFirst : public GraphStrategy {
 public:
  std::string Name() const override { return "dfs"; }
  std::vector<int> NextRoute(const GraphTrial& trial) override {
    if (trial.AllVisited()) return {};
    if (stack_.empty()) stack_.push_back(trial.current_node());
    while (!stack_.empty()) {
      const int top = stack_.back();
      for (const PlaceGraph::Edge& e : trial.graph().edges[static_cast<size_t>(top)]) {
        if (trial.visited()[static_cast<size_t>(e.to)]) continue;
        stack_.push_back(e.to);
        return {top, e.to};  // nearest unvisited neighbour first
      }
      stack_.pop_back();
      if (!stack_.empty()) return {top, stack_.back()};  // backtrack one edge
    }
    return {};
  }

 private:
  std::vector<int> stack_;  // the depth-first tree path from the origin
};

// Breadth-first targets, each followed by a return to a relocalization node.
class ExploreAndReturn : public GraphStrategy {
 public:
  explicit ExploreAndReturn(bool to_origin) : to_origin_(to_origin) {}
  std::string Name() const override {
    return to_origin_ ? "return-to-origin" : "return-to-nearest";
  }
  std::vector<int> NextRoute(const GraphTrial& trial) override {
    if (trial.AllVisited()) return {};
    if (returning_) {
      returning_ = false;
      const int here = trial.current_node();
      int back = 0;
      if (!to_origin_) {
        // The nearest previously explored camera, through the known graph.
        const std::vector<double> d = ShortestLengths(trial.graph(), here, trial.visited());
        double best = std::numeric_limits<double>::infinity();
        back = -1;
        for (int v = 0; v < trial.graph().size(); ++v) {
          if (v == here || !trial.visited()[static_cast<size_t>(v)]) continue;
          if (d[static_cast<size_t>(v)] < best) {
            best = d[static_cast<size_t>(v)];
            back = v;
          }
        }
      }
      if (back >= 0 && back != here) return ShortestThroughKnown(trial, back);
    }
    const int target = targets_.Next(trial);
    if (target < 0) return {};
    returning_ = true;
    return ShortestThroughKnown(trial, target);
  }

 private:
  bool to_origin_;
  bool returning_ = false;
  BreadthFirstTargets targets_;
};

class MegerAStarStrategy : public GraphStrategy {
 public:
  MegerAStarStrategy(double alpha, const MegerSearchOptions& search)
      : alpha_(alpha), search_(search) {}
  std::string Name() const override { return "astar"; }
  std::vector<int> NextRoute(const GraphTrial& trial) override {
    const int target = targets_.Next(trial);
    if (target < 0) return {};
    MegerSearchOptions search = search_;
    search.allowed_nodes = KnownPlus(trial, target);
    const MegerCostOptions cost = MegerNormalizers(trial, search.allowed_nodes, alpha_);
    const Route r = MegerAStar(trial.graph(), trial.current_node(), target,
                               EkfRouteUncertainty(trial.ekf()), cost, search);
    if (!r.found) {
      throw InputError("graph exploration: A* found no route to node " + std::to_string(target));
    }
    ++stats_.planner_calls;
    stats_.expansions += r.expansions;
    stats_.traversals += r.traversals;
    if (r.termination == RouteTermination::kBudgetExhausted) ++stats_.budget_exhausted;
    return r.nodes;
  }
  StrategyStats stats() const override { return stats_; }

 private:
  double alpha_;
  MegerSearchOptions search_;
  BreadthFirstTargets targets_;
  StrategyStats stats_;
};

}  // namespace

std::vector<int> BreadthFirstOrder(const PlaceGraph& graph, int origin) {
  std::vector<int> order;
  std::vector<bool> seen(static_cast<size_t>(graph.size()), false);
  std::deque<int> queue = {origin};
  seen[static_cast<size_t>(origin)] = true;
  while (!queue.empty()) {
    const int v = queue.front();
    queue.pop_front();
    order.push_back(v);
    for (const PlaceGraph::Edge& e : graph.edges[static_cast<size_t>(v)]) {
      if (seen[static_cast<size_t>(e.to)]) continue;
      seen[static_cast<size_t>(e.to)] = true;
      queue.push_back(e.to);
    }
  }
  return order;
}

MegerCostOptions MegerNormalizers(const GraphTrial& trial, const std::vector<bool>& allowed,
                                  double alpha) {
  const PlaceGraph& graph = trial.graph();
  double diameter = 0.0, edge_sum = 0.0;
  int edge_count = 0;
  for (int v = 0; v < graph.size(); ++v) {
    for (const PlaceGraph::Edge& e : graph.edges[static_cast<size_t>(v)]) {
      edge_sum += e.length_m;
      ++edge_count;
    }
    if (!allowed[static_cast<size_t>(v)]) continue;
    for (const double d : ShortestLengths(graph, v, allowed)) {
      if (std::isfinite(d)) diameter = std::max(diameter, d);
    }
  }
  const double mean_edge = edge_count > 0 ? edge_sum / edge_count : 1.0;
  MegerCostOptions cost;
  cost.alpha = alpha;
  cost.max_distance_m = std::max(diameter, 1e-3);
  cost.max_uncertainty =
      trial.RobotTrace() + OdometryTraceGrowth(GraphEkfOptions(trial.world().world),
                                               trial.world().world.target, cost.max_distance_m,
                                               mean_edge);
  return cost;
}

std::unique_ptr<GraphStrategy> MakeDepthFirst() { return std::make_unique<DepthFirst>(); }
std::unique_ptr<GraphStrategy> MakeReturnToOrigin() {
  return std::make_unique<ExploreAndReturn>(true);
}
std::unique_ptr<GraphStrategy> MakeReturnToNearest() {
  return std::make_unique<ExploreAndReturn>(false);
}
std::unique_ptr<GraphStrategy> MakeMegerAStarStrategy(double alpha,
                                                      const MegerSearchOptions& search) {
  return std::make_unique<MegerAStarStrategy>(alpha, search);
}

std::unique_ptr<GraphStrategy> MakeGraphStrategy(const std::string& name, double alpha,
                                                 const MegerSearchOptions& search) {
  if (name == "dfs") return MakeDepthFirst();
  if (name == "return-to-origin") return MakeReturnToOrigin();
  if (name == "return-to-nearest") return MakeReturnToNearest();
  if (name == "astar") return MakeMegerAStarStrategy(alpha, search);
  throw InputError("unknown graph strategy '" + name +
                   "' (dfs, return-to-origin, return-to-nearest, astar)");
}

void RunStrategy(GraphStrategy* strategy, GraphTrial* trial, int stop_after_visited,
                 int max_routes) {
  for (int routes = 0;; ++routes) {
    if (routes >= max_routes) {
      throw InputError("graph exploration: " + strategy->Name() + " drove " +
                       std::to_string(max_routes) + " routes without finishing");
    }
    const std::vector<int> route = strategy->NextRoute(*trial);
    if (route.empty()) return;
    const int before = trial->num_visited();
    trial->DriveRoute(route);
    // Stop between routes: after the one that did not add a node (for the
    // explore-and-return strategies, the return that follows the last one).
    if (stop_after_visited > 0 && trial->num_visited() >= stop_after_visited &&
        trial->num_visited() == before) {
      return;
    }
  }
}

}  // namespace sightline::exploration
