#include "exploration/graph/meger_astar.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

#include "estimation/geometry/error.h"

namespace sightline::exploration {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

void CheckNode(const PlaceGraph& graph, int node, const char* what) {
  if (node < 0 || node >= graph.size()) {
    throw InputError(std::string("route planning: ") + what + " node " + std::to_string(node) +
                     " is not in the graph (" + std::to_string(graph.size()) + " nodes)");
  }
}

bool Allowed(const std::vector<bool>& allowed, int node) {
  return allowed.empty() || allowed[static_cast<size_t>(node)];
}

// One partial route of the search: its last node, how it got there (parent
// state) and the uncertainty it carries.
struct SearchState {
  int node = -1;
  int parent = -1;
  double length_m = 0.0;
  double trace = 0.0;
  double cost = 0.0;  // Eq. 2 of the route so far
  double f = 0.0;     // cost + heuristic
  std::unique_ptr<RouteUncertainty> uncertainty;
  bool open = true;  // on the open list and not pruned
};

struct OpenEntry {
  double f;
  double length_m;
  int state;
};
// Lowest f first; ties: the shorter route, then the older state.
struct OpenOrder {
  bool operator()(const OpenEntry& a, const OpenEntry& b) const {
    if (a.f != b.f) return a.f > b.f;
    if (a.length_m != b.length_m) return a.length_m > b.length_m;
    return a.state > b.state;
  }
};

std::vector<int> RouteOf(const std::vector<SearchState>& states, int s) {
  std::vector<int> nodes;
  for (; s >= 0; s = states[static_cast<size_t>(s)].parent) {
    nodes.push_back(states[static_cast<size_t>(s)].node);
  }
  std::reverse(nodes.begin(), nodes.end());
  return nodes;
}

bool OnRoute(const std::vector<SearchState>& states, int s, int node) {
  for (; s >= 0; s = states[static_cast<size_t>(s)].parent) {
    if (states[static_cast<size_t>(s)].node == node) return true;
  }
  return false;
}

}  // namespace

const PlaceGraph::Edge* PlaceGraph::FindEdge(int from, int to) const {
  if (from < 0 || from >= size()) return nullptr;
  for (const Edge& e : edges[static_cast<size_t>(from)]) {
    if (e.to == to) return &e;
  }
  return nullptr;
}

void PlaceGraph::AddStraightEdge(int a, int b, double step_m) {
  if (edges.size() < nodes.size()) edges.resize(nodes.size());
  const Eigen::Vector2d pa = nodes[static_cast<size_t>(a)], pb = nodes[static_cast<size_t>(b)];
  const double length = (pb - pa).norm();
  const auto add = [&](int from, int to, const Eigen::Vector2d& p, const Eigen::Vector2d& q) {
    const double yaw = std::atan2(q.y() - p.y(), q.x() - p.x());
    Edge e;
    e.to = to;
    e.length_m = length;
    e.path.poses_map_robot.push_back(Pose2(p.x(), p.y(), yaw));
    const Eigen::Vector2d u =
        length > 0.0 ? Eigen::Vector2d((q - p) / length) : Eigen::Vector2d(1, 0);
    for (double s = step_m; step_m > 0.0 && s < length - 1e-9; s += step_m) {
      const Eigen::Vector2d x = p + s * u;
      e.path.poses_map_robot.push_back(Pose2(x.x(), x.y(), yaw));
    }
    e.path.poses_map_robot.push_back(Pose2(q.x(), q.y(), yaw));
    edges[static_cast<size_t>(from)].push_back(std::move(e));
  };
  add(a, b, pa, pb);
  add(b, a, pb, pa);
}

EkfRouteUncertainty::EkfRouteUncertainty(const camnet::CameraNetworkEkf& ekf) : ekf_(ekf) {}

std::unique_ptr<RouteUncertainty> EkfRouteUncertainty::Clone() const {
  return std::make_unique<EkfRouteUncertainty>(*this);
}

void EkfRouteUncertainty::Traverse(const PlannedPath& path) {
  if (path.poses_map_robot.size() < 2) return;
  PlannedPath from_mean = path;
  from_mean.poses_map_robot.front() = ekf_.pose_map_robot();
  Rng unused(0);  // the EKF's prediction is deterministic
  ekf_.IntegratePredictedObservations(from_mean, unused);
}

double EkfRouteUncertainty::Trace() const { return ekf_.robot_covariance().trace(); }

bool MegerCostOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& s) {
    if (why != nullptr) *why = s;
    return false;
  };
  if (!(alpha >= 0.0 && alpha <= 1.0)) return fail("alpha must be in [0, 1]");
  if (!(max_distance_m > 0.0) || !std::isfinite(max_distance_m)) {
    return fail("max_distance_m must be > 0 and finite");
  }
  if (!(max_uncertainty > 0.0) || !std::isfinite(max_uncertainty)) {
    return fail("max_uncertainty must be > 0 and finite");
  }
  return true;
}

bool MegerSearchOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& s) {
    if (why != nullptr) *why = s;
    return false;
  };
  if (max_routes_per_node < 1) return fail("max_routes_per_node must be >= 1");
  if (max_traversals < 0) return fail("max_traversals must be >= 0 (0: unbounded)");
  return true;
}

const char* TerminationName(RouteTermination termination) {
  switch (termination) {
    case RouteTermination::kGoalReached:
      return "goal_reached";
    case RouteTermination::kBudgetExhausted:
      return "budget_exhausted";
    case RouteTermination::kStartIsGoal:
      return "start_is_goal";
    case RouteTermination::kUnreachable:
      return "unreachable";
  }
  return "?";
}

namespace {

// Dijkstra from 'start' through the allowed nodes, stopping once 'goal' (if
// >= 0) is settled: the lengths and each node's predecessor.
void Dijkstra(const PlaceGraph& graph, int start, int goal, const std::vector<bool>& allowed,
              std::vector<double>* dist, std::vector<int>* parent) {
  dist->assign(static_cast<size_t>(graph.size()), kInf);
  parent->assign(static_cast<size_t>(graph.size()), -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  (*dist)[static_cast<size_t>(start)] = 0.0;
  open.push({0.0, start});
  while (!open.empty()) {
    const auto [d, u] = open.top();
    open.pop();
    if (d > (*dist)[static_cast<size_t>(u)]) continue;
    if (u == goal) return;
    for (const PlaceGraph::Edge& e : graph.edges[static_cast<size_t>(u)]) {
      if (!Allowed(allowed, e.to)) continue;
      const double nd = d + e.length_m;
      if (nd < (*dist)[static_cast<size_t>(e.to)]) {
        (*dist)[static_cast<size_t>(e.to)] = nd;
        (*parent)[static_cast<size_t>(e.to)] = u;
        open.push({nd, e.to});
      }
    }
  }
}

}  // namespace

std::vector<double> ShortestLengths(const PlaceGraph& graph, int start,
                                    const std::vector<bool>& allowed_nodes) {
  CheckNode(graph, start, "start");
  std::vector<double> dist;
  std::vector<int> parent;
  Dijkstra(graph, start, -1, allowed_nodes, &dist, &parent);
  return dist;
}

Route ShortestRoute(const PlaceGraph& graph, int start, int goal,
                    const std::vector<bool>& allowed_nodes) {
  CheckNode(graph, start, "start");
  CheckNode(graph, goal, "goal");
  Route route;
  if (start == goal) {
    route.nodes = {start};
    route.found = true;
    route.termination = RouteTermination::kStartIsGoal;
    return route;
  }
  std::vector<double> dist;
  std::vector<int> parent;
  Dijkstra(graph, start, goal, allowed_nodes, &dist, &parent);
  if (!std::isfinite(dist[static_cast<size_t>(goal)])) return route;
  for (int v = goal; v >= 0; v = parent[static_cast<size_t>(v)]) route.nodes.push_back(v);
  std::reverse(route.nodes.begin(), route.nodes.end());
  route.length_m = dist[static_cast<size_t>(goal)];
  route.cost = route.length_m;
  route.found = true;
  route.termination = RouteTermination::kGoalReached;
  return route;
}

double TraceAlongRoute(const PlaceGraph& graph, const std::vector<int>& nodes,
                       const RouteUncertainty& initial) {
  std::unique_ptr<RouteUncertainty> u = initial.Clone();
  for (size_t i = 1; i < nodes.size(); ++i) {
    const PlaceGraph::Edge* e = graph.FindEdge(nodes[i - 1], nodes[i]);
    if (e == nullptr) {
      throw InputError("route planning: no edge from node " + std::to_string(nodes[i - 1]) +
                       " to node " + std::to_string(nodes[i]));
    }
    u->Traverse(e->path);
  }
  return u->Trace();
}

// The search. f = C(route so far) + alpha * |x_node - x_goal| / maxdist,
// Meger et al.'s straight-line heuristic (Sec. IV). Its distance part never
// overestimates the distance still to drive. The uncertainty part of the
// rest of the route has no useful bound: one detection by a well-mapped
// camera can cut trace(P) to about that camera's own uncertainty, so the
// only sure bound on the remaining change is -(1 - alpha) trace(P_now) /
// maxuncert, which would cancel the uncertainty out of f and leave a
// distance-only search. Like Meger et al. we take the remaining change as 0:
// exact for alpha = 1 (A* with an admissible, consistent heuristic: the
// route is Dijkstra's), and optimistic for every completion whose trace does
// not fall below today's (odometry between cameras only adds to it). A
// completion past a camera can end cheaper than f promised, so for alpha < 1
// the first goal off the open list approximates the cheapest route: trace(P)
// is not a sufficient statistic (their Sec. IV), and routes are kept simple
// (no node twice) with at most max_routes_per_node non-dominated partial
// routes per node.
Route MegerAStar(const PlaceGraph& graph, int start, int goal, const RouteUncertainty& initial,
                 const MegerCostOptions& cost, const MegerSearchOptions& search) {
  std::string why;
  if (!cost.IsValid(&why)) throw InputError("Meger A*: cost options: " + why);
  if (!search.IsValid(&why)) throw InputError("Meger A*: search options: " + why);
  CheckNode(graph, start, "start");
  CheckNode(graph, goal, "goal");
  if (!search.allowed_nodes.empty() &&
      search.allowed_nodes.size() != static_cast<size_t>(graph.size())) {
    throw InputError("Meger A*: allowed_nodes has " + std::to_string(search.allowed_nodes.size()) +
                     " entries for " + std::to_string(graph.size()) + " nodes");
  }
  if (!Allowed(search.allowed_nodes, start) || !Allowed(search.allowed_nodes, goal)) {
    throw InputError("Meger A*: start and goal must be allowed nodes");
  }
  const double alpha = cost.alpha;
  const auto route_cost = [&](double length_m, double trace) {
    return alpha * length_m / cost.max_distance_m + (1.0 - alpha) * trace / cost.max_uncertainty;
  };
  const Eigen::Vector2d goal_position = graph.nodes[static_cast<size_t>(goal)];
  const auto heuristic = [&](int node) {
    return alpha * (graph.nodes[static_cast<size_t>(node)] - goal_position).norm() /
           cost.max_distance_m;
  };
  // With alpha = 1 the uncertainty never enters the cost: it is propagated
  // only along the answer, once.
  const bool distance_only = alpha >= 1.0;

  Route route;
  if (start == goal) {
    route.nodes = {start};
    route.final_trace = initial.Trace();
    route.cost = route_cost(0.0, route.final_trace);
    route.found = true;
    route.termination = RouteTermination::kStartIsGoal;
    return route;
  }

  std::vector<SearchState> states;
  std::vector<std::vector<int>> kept(static_cast<size_t>(graph.size()));
  std::priority_queue<OpenEntry, std::vector<OpenEntry>, OpenOrder> open;
  {
    SearchState s;
    s.node = start;
    s.trace = distance_only ? 0.0 : initial.Trace();
    s.cost = route_cost(0.0, s.trace);
    s.f = s.cost + heuristic(start);
    s.uncertainty = initial.Clone();
    states.push_back(std::move(s));
    kept[static_cast<size_t>(start)].push_back(0);
    open.push({states[0].f, 0.0, 0});
  }
  int best_goal = -1;  // cheapest goal state generated so far
  bool budget_exhausted = false;
  int found_state = -1;
  while (!open.empty() && !budget_exhausted) {
    const OpenEntry top = open.top();
    open.pop();
    SearchState& current = states[static_cast<size_t>(top.state)];
    if (!current.open) continue;
    current.open = false;
    if (current.node == goal) {
      found_state = top.state;
      break;
    }
    ++route.expansions;
    const int current_index = top.state;
    for (const PlaceGraph::Edge& e : graph.edges[static_cast<size_t>(current.node)]) {
      if (!Allowed(search.allowed_nodes, e.to)) continue;
      if (OnRoute(states, current_index, e.to)) continue;
      const SearchState& parent = states[static_cast<size_t>(current_index)];
      const double length = parent.length_m + e.length_m;
      // A route's cost is at least its distance term: routes that cannot
      // beat a goal route already found are dropped before propagation.
      const double lower_bound = alpha * length / cost.max_distance_m + heuristic(e.to);
      if (best_goal >= 0 && lower_bound >= states[static_cast<size_t>(best_goal)].cost) continue;
      std::unique_ptr<RouteUncertainty> u;
      double trace = 0.0;
      if (!distance_only) {
        if (search.max_traversals > 0 && route.traversals >= search.max_traversals) {
          budget_exhausted = true;
          break;
        }
        u = parent.uncertainty->Clone();
        u->Traverse(e.path);
        ++route.traversals;
        trace = u->Trace();
      }
      const double c = route_cost(length, trace);
      const double f = c + heuristic(e.to);
      // Dominance among the partial routes kept at e.to.
      std::vector<int>& at = kept[static_cast<size_t>(e.to)];
      bool dominated = false;
      for (int k : at) {
        const SearchState& other = states[static_cast<size_t>(k)];
        if (other.length_m <= length && (distance_only || other.trace <= trace)) {
          dominated = true;
          break;
        }
      }
      if (dominated) continue;
      std::vector<int> survivors;
      for (int k : at) {
        SearchState& other = states[static_cast<size_t>(k)];
        if (length <= other.length_m && (distance_only || trace <= other.trace)) {
          other.open = false;
          other.uncertainty.reset();
        } else {
          survivors.push_back(k);
        }
      }
      at = std::move(survivors);
      if (static_cast<int>(at.size()) >= search.max_routes_per_node) {
        // Full: the new route replaces the worst open one, if it is better.
        int worst = -1;
        for (int k : at) {
          const SearchState& other = states[static_cast<size_t>(k)];
          if (other.open && (worst < 0 || other.f > states[static_cast<size_t>(worst)].f)) {
            worst = k;
          }
        }
        if (worst < 0 || states[static_cast<size_t>(worst)].f <= f) continue;
        states[static_cast<size_t>(worst)].open = false;
        states[static_cast<size_t>(worst)].uncertainty.reset();
        at.erase(std::find(at.begin(), at.end(), worst));
      }
      SearchState child;
      child.node = e.to;
      child.parent = current_index;
      child.length_m = length;
      child.trace = trace;
      child.cost = c;
      child.f = f;
      child.uncertainty = std::move(u);
      const int index = static_cast<int>(states.size());
      states.push_back(std::move(child));  // 'parent' and 'current' may dangle from here
      at.push_back(index);
      open.push({f, length, index});
      if (e.to == goal && (best_goal < 0 || c < states[static_cast<size_t>(best_goal)].cost)) {
        best_goal = index;
      }
    }
    // Expanded: its children carry their own copies.
    if (!budget_exhausted) states[static_cast<size_t>(current_index)].uncertainty.reset();
  }

  if (found_state < 0 && budget_exhausted) found_state = best_goal;
  if (found_state >= 0) {
    const SearchState& s = states[static_cast<size_t>(found_state)];
    route.nodes = RouteOf(states, found_state);
    route.length_m = s.length_m;
    route.found = true;
    route.termination =
        budget_exhausted ? RouteTermination::kBudgetExhausted : RouteTermination::kGoalReached;
    if (distance_only) {
      route.final_trace = TraceAlongRoute(graph, route.nodes, initial);
      route.traversals += static_cast<int>(route.nodes.size()) - 1;
    } else {
      route.final_trace = s.trace;
    }
    route.cost = route_cost(route.length_m, route.final_trace);
    return route;
  }
  if (budget_exhausted) {
    // No route to the goal within the budget: the shortest one.
    Route shortest = ShortestRoute(graph, start, goal, search.allowed_nodes);
    if (shortest.found) {
      route.nodes = shortest.nodes;
      route.length_m = shortest.length_m;
      route.final_trace = TraceAlongRoute(graph, route.nodes, initial);
      route.traversals += static_cast<int>(route.nodes.size()) - 1;
      route.cost = route_cost(route.length_m, route.final_trace);
      route.found = true;
      route.termination = RouteTermination::kBudgetExhausted;
    }
    return route;
  }
  route.termination = RouteTermination::kUnreachable;
  return route;
}

}  // namespace sightline::exploration
