// Meger, Rekleitis & Dudek 2008 (IROS), "Heuristic Search Planning to Reduce
// Exploration Uncertainty", Sec. IV: A* over a graph of places with the cost
//   C(p) = alpha * length(p) / maxdist + (1 - alpha) * trace(P(p)) / maxuncert   (Eq. 2)
// where P(p) is the robot's covariance at the end of route p, propagated by
// a clone of the filter that follows the route and integrates the
// observations it predicts on the way. alpha = 1 plans by distance only,
// alpha = 0 by uncertainty only.
//
// The planner knows nothing of the filter: a RouteUncertainty carries the
// uncertainty along a route (EkfRouteUncertainty wraps the camera-network
// EKF), so the same search serves graph worlds and grid worlds.
#ifndef SIGHTLINE_EXPLORATION_GRAPH_MEGER_ASTAR_H_
#define SIGHTLINE_EXPLORATION_GRAPH_MEGER_ASTAR_H_

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "estimation/belief/belief.h"
#include "estimation/camnet/camera_network_ekf.h"

namespace sightline::exploration {

// A graph of places the robot can drive between. Edges are directed (add
// both directions for a two-way passage); 'path' is the drive from this node
// to 'to' (its first pose at this node, its last at 'to').
struct PlaceGraph {
  struct Edge {
    int to = -1;
    double length_m = 0.0;
    PlannedPath path;
  };
  std::vector<Eigen::Vector2d> nodes;    // map frame, m
  std::vector<std::vector<Edge>> edges;  // by source node

  int size() const { return static_cast<int>(nodes.size()); }
  // The edge from 'from' to 'to', or nullptr.
  const Edge* FindEdge(int from, int to) const;
  // Adds both directions of a straight passage between 'a' and 'b': the
  // path drives from one node to the other facing along the edge, with a
  // pose every 'step_m' from its start (0: the two end poses only).
  void AddStraightEdge(int a, int b, double step_m = 0.0);
};

// The uncertainty carried along a route.
class RouteUncertainty {
 public:
  virtual ~RouteUncertainty() = default;
  virtual std::unique_ptr<RouteUncertainty> Clone() const = 0;
  // Follows 'path' (which starts where the route is now) and integrates the
  // observations predicted on the way.
  virtual void Traverse(const PlannedPath& path) = 0;
  // The scalar the cost uses: trace of the robot pose covariance.
  virtual double Trace() const = 0;
};

// The camera-network EKF's robot uncertainty along a route: a clone of the
// filter that follows the edge paths and integrates the detections its
// mapped cameras would make (CameraNetworkEkf::IntegratePredictedObservations:
// covariance-only updates at the predicted poses).
class EkfRouteUncertainty : public RouteUncertainty {
 public:
  explicit EkfRouteUncertainty(const camnet::CameraNetworkEkf& ekf);
  std::unique_ptr<RouteUncertainty> Clone() const override;
  // The clone drives from its own mean pose: the path's first pose (where
  // the plan starts) is replaced by it, so the turn from the clone's heading
  // into the path is part of the first motion, as the robot would drive it.
  void Traverse(const PlannedPath& path) override;
  // Trace of the robot's 3x3 covariance over (x, y, yaw) in the additive
  // perturbation of CameraNetworkEkf::robot_covariance(), m^2 + rad^2: the
  // robot block of Meger et al.'s trace(P) (their Eq. 2 mixes units too).
  double Trace() const override;
  const camnet::CameraNetworkEkf& ekf() const { return ekf_; }

 private:
  camnet::CameraNetworkEkf ekf_;
};

// The two normalizers of Eq. 2 are "a rough estimate of [each quantity's]
// maximum possible value" (Meger et al., Sec. II).
struct MegerCostOptions {
  double alpha = 0.5;            // in [0, 1]
  double max_distance_m = 0.0;   // > 0
  double max_uncertainty = 0.0;  // > 0, in the units of RouteUncertainty::Trace()
  bool IsValid(std::string* why) const;
};

// How far the search may go. Because trace(P) depends on the whole route,
// a search state is a partial route with its propagated uncertainty, not a
// node; these bound the number of such states.
struct MegerSearchOptions {
  // Routes never revisit a node (loops are not considered, as in Meger et
  // al.'s A*; their Sec. IV notes that loops can reduce uncertainty).
  // Per node, at most this many partial routes are kept, none dominated by
  // another (shorter-or-equal length and lower-or-equal trace).
  int max_routes_per_node = 2;
  // Uncertainty propagations (edge traversals of a RouteUncertainty) per
  // search; 0 = unbounded. When the budget runs out, the best route found to
  // the goal is returned, or the shortest route if none was.
  int max_traversals = 0;
  // Nodes the route may use (empty: all); start and goal must be allowed.
  std::vector<bool> allowed_nodes;
  bool IsValid(std::string* why) const;
};

enum class RouteTermination {
  kGoalReached,      // the goal came off the open list: the A* answer
  kBudgetExhausted,  // max_traversals reached: best found so far (or shortest)
  kStartIsGoal,
  kUnreachable,  // no route through the allowed nodes
};
const char* TerminationName(RouteTermination termination);

struct Route {
  std::vector<int> nodes;  // start ... goal
  double length_m = 0.0;
  double final_trace = 0.0;  // RouteUncertainty::Trace() at the goal
  double cost = 0.0;         // Eq. 2 (for ShortestRoute: the length)
  bool found = false;
  RouteTermination termination = RouteTermination::kUnreachable;
  int expansions = 0;  // partial routes taken off the open list and extended
  int traversals = 0;  // uncertainty propagations
};

// Meger et al.'s A*. Throws InputError for invalid options or nodes.
Route MegerAStar(const PlaceGraph& graph, int start, int goal, const RouteUncertainty& initial,
                 const MegerCostOptions& cost, const MegerSearchOptions& search = {});

// Dijkstra's shortest route through the allowed nodes (empty: all);
// final_trace is not computed (0). Deterministic for ties (lower node first).
Route ShortestRoute(const PlaceGraph& graph, int start, int goal,
                    const std::vector<bool>& allowed_nodes = {});
// Shortest-route lengths from 'start' to every node (infinity when
// unreachable through the allowed nodes).
std::vector<double> ShortestLengths(const PlaceGraph& graph, int start,
                                    const std::vector<bool>& allowed_nodes = {});

// 'initial' driven along the route's edges; returns the trace at the end.
double TraceAlongRoute(const PlaceGraph& graph, const std::vector<int>& nodes,
                       const RouteUncertainty& initial);

}  // namespace sightline::exploration

#endif  // SIGHTLINE_EXPLORATION_GRAPH_MEGER_ASTAR_H_
