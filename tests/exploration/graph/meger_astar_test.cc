// Meger et al. 2008's A* (Sec. IV): with alpha = 1 it is the shortest-route
// planner, and lowering alpha trades distance for uncertainty (their
// Fig. 6; issue #6 scenario (c)).
#include "exploration/graph/meger_astar.h"

#include <gtest/gtest.h>

#include <limits>
#include <map>

#include "exploration/graph/graph_trial.h"
#include "exploration/graph/meger2008_suite.h"
#include "exploration/graph/strategies.h"
#include "tests/exploration/graph/graph_fixtures.h"
#include "tests/support/test_support.h"

namespace sightline::exploration {
namespace {

// A stand-in for a filter: the trace grows with the distance driven and
// drops to a beacon's value on arriving at one.
class BeaconUncertainty : public RouteUncertainty {
 public:
  BeaconUncertainty(double trace, std::map<std::pair<double, double>, double> beacons)
      : trace_(trace), beacons_(std::move(beacons)) {}
  std::unique_ptr<RouteUncertainty> Clone() const override {
    return std::make_unique<BeaconUncertainty>(*this);
  }
  void Traverse(const PlannedPath& path) override {
    trace_ += 0.1 * path.LengthM();
    const Pose2& end = path.poses_map_robot.back();
    const auto it = beacons_.find({end.x, end.y});
    if (it != beacons_.end()) trace_ = std::min(trace_, it->second);
    ++traversals;
  }
  double Trace() const override { return trace_; }
  int traversals = 0;

 private:
  double trace_;
  std::map<std::pair<double, double>, double> beacons_;
};

// The graph: S (0, 0) and G (10, 0) joined directly and through a beacon B
// (5, 4).
PlaceGraph Detour() {
  PlaceGraph g;
  g.nodes = {{0, 0}, {10, 0}, {5, 4}};
  g.edges.resize(3);
  g.AddStraightEdge(0, 1);
  g.AddStraightEdge(0, 2);
  g.AddStraightEdge(2, 1);
  return g;
}

MegerCostOptions Cost(double alpha) {
  MegerCostOptions c;
  c.alpha = alpha;
  c.max_distance_m = 20.0;
  c.max_uncertainty = 2.0;
  return c;
}

// Textbook Dijkstra (O(n^2)), independent of the planner's.
std::vector<int> DijkstraRoute(const PlaceGraph& g, int start, int goal, double* length) {
  const int n = g.size();
  std::vector<double> d(static_cast<size_t>(n), std::numeric_limits<double>::infinity());
  std::vector<int> parent(static_cast<size_t>(n), -1);
  std::vector<bool> done(static_cast<size_t>(n), false);
  d[static_cast<size_t>(start)] = 0.0;
  for (int it = 0; it < n; ++it) {
    int u = -1;
    for (int v = 0; v < n; ++v) {
      if (!done[static_cast<size_t>(v)] &&
          (u < 0 || d[static_cast<size_t>(v)] < d[static_cast<size_t>(u)]))
        u = v;
    }
    done[static_cast<size_t>(u)] = true;
    for (const PlaceGraph::Edge& e : g.edges[static_cast<size_t>(u)]) {
      if (d[static_cast<size_t>(u)] + e.length_m < d[static_cast<size_t>(e.to)]) {
        d[static_cast<size_t>(e.to)] = d[static_cast<size_t>(u)] + e.length_m;
        parent[static_cast<size_t>(e.to)] = u;
      }
    }
  }
  *length = d[static_cast<size_t>(goal)];
  std::vector<int> route;
  for (int v = goal; v >= 0; v = parent[static_cast<size_t>(v)]) route.insert(route.begin(), v);
  return route;
}

TEST(MegerAStarTest, DistanceOnlyTakesTheDirectEdgeAndUncertaintyTheBeacon) {
  const PlaceGraph g = Detour();
  const BeaconUncertainty u(0.5, {{{5.0, 4.0}, 0.05}});
  const Route direct = MegerAStar(g, 0, 1, u, Cost(1.0));
  ASSERT_TRUE(direct.found);
  EXPECT_EQ(direct.nodes, (std::vector<int>{0, 1}));
  EXPECT_EQ(direct.termination, RouteTermination::kGoalReached);
  EXPECT_DOUBLE_EQ(direct.length_m, 10.0);
  EXPECT_NEAR(direct.final_trace, 1.5, 1e-12);
  EXPECT_NEAR(direct.cost, 10.0 / 20.0, 1e-12);
  const Route careful = MegerAStar(g, 0, 1, u, Cost(0.1));
  EXPECT_EQ(careful.nodes, (std::vector<int>{0, 2, 1}));
  EXPECT_NEAR(careful.length_m, 2.0 * std::hypot(5.0, 4.0), 1e-12);
  EXPECT_NEAR(careful.final_trace, 0.05 + 0.1 * std::hypot(5.0, 4.0), 1e-12);
  EXPECT_NEAR(careful.cost, 0.1 * careful.length_m / 20.0 + 0.9 * careful.final_trace / 2.0, 1e-12);
}

TEST(MegerAStarTest, WithAlphaOneTheRouteIsDijkstrasOnSeededGraphs) {
  int compared = 0;
  for (const GraphKind kind : {GraphKind::kComplete, GraphKind::kDelaunay, GraphKind::kHospital}) {
    for (uint64_t seed = 1; seed <= 4; ++seed) {
      const auto world = TestWorld(kind, 20, seed);
      GraphTrial trial(world, seed);
      // Map part of the network, so the EKF's clones have cameras to see.
      std::unique_ptr<GraphStrategy> init = MakeReturnToNearest();
      RunStrategy(init.get(), &trial, 8);
      const EkfRouteUncertainty u(trial.ekf());
      for (int goal = 0; goal < world->graph.size(); goal += 3) {
        const int start = trial.current_node();
        if (goal == start) continue;
        double length = 0.0;
        const std::vector<int> expected = DijkstraRoute(world->graph, start, goal, &length);
        MegerCostOptions cost = MegerNormalizers(trial, std::vector<bool>(20, true), 1.0);
        const Route r = MegerAStar(world->graph, start, goal, u, cost);
        ASSERT_TRUE(r.found);
        EXPECT_EQ(r.termination, RouteTermination::kGoalReached);
        EXPECT_EQ(r.nodes, expected) << GraphKindName(kind) << " seed " << seed << " goal " << goal;
        EXPECT_NEAR(r.length_m, length, 1e-9);
        EXPECT_EQ(ShortestRoute(world->graph, start, goal).nodes, expected);
        // The uncertainty was propagated along the answer only.
        EXPECT_EQ(r.traversals, static_cast<int>(r.nodes.size()) - 1);
        EXPECT_NEAR(r.final_trace, TraceAlongRoute(world->graph, r.nodes, u), 1e-12);
        // Also with uncertainty propagated everywhere (alpha just below 1).
        cost.alpha = 1.0 - 1e-12;
        EXPECT_EQ(MegerAStar(world->graph, start, goal, u, cost).nodes, expected);
        ++compared;
      }
    }
  }
  EXPECT_GT(compared, 60);
}

TEST(MegerAStarTest, LoweringAlphaLengthensTheRouteAndLowersTheUncertaintyOver20Graphs) {
  // The single-path experiment (Fig. 6) on 20 seeded worlds of 12 cameras,
  // the three graph kinds mixed: return-to-nearest maps half the network,
  // then A* plans to a fixed new node for each alpha and the route is driven.
  Meger2008Options o;
  o.sizes = {12};
  std::map<double, double> distance, trace, planned;
  int differ = 0;
  for (int i = 0; i < 20; ++i) {
    const Meger2008TaskResult r =
        RunMeger2008Task(o, {12, i, Meger2008Experiment::kSinglePath}, &TestHospital());
    ASSERT_EQ(r.single_path.size(), o.alphas.size());
    for (const SinglePathRow& row : r.single_path) {
      distance[row.alpha] += row.distance_m / 20.0;
      trace[row.alpha] += row.final_robot_trace / 20.0;
      planned[row.alpha] += row.planned_final_trace / 20.0;
      EXPECT_GE(row.distance_m, row.shortest_distance_m - 1e-9);
      EXPECT_EQ(row.route.front(), row.start);
      EXPECT_EQ(row.route.back(), row.goal);
    }
    differ += r.single_path.front().route != r.single_path.back().route;
    EXPECT_DOUBLE_EQ(r.single_path.back().distance_m, r.single_path.back().shortest_distance_m);
  }
  for (const auto& [alpha, d] : distance) {
    std::cout << "alpha " << alpha << ": distance " << d << " m, final robot trace " << trace[alpha]
              << " (planned " << planned[alpha] << ")\n";
  }
  EXPECT_GT(differ, 3) << "alpha never changed the route";
  // Monotone in alpha (0.1 < 0.5 < 0.9 < 1).
  const std::vector<double> alphas = o.alphas;
  for (size_t k = 1; k < alphas.size(); ++k) {
    EXPECT_GE(distance[alphas[k - 1]], distance[alphas[k]] - 1e-9);
    EXPECT_LE(trace[alphas[k - 1]], trace[alphas[k]] * 1.02);
  }
  EXPECT_GT(distance[0.1], distance[1.0] * 1.02);
  EXPECT_LT(trace[0.1], trace[1.0] * 0.9);
  // The planner's prediction is what the filter then does.
  for (const auto& [alpha, t] : trace) EXPECT_NEAR(planned[alpha], t, 0.15 * t);
}

TEST(MegerAStarTest, EkfRouteUncertaintyPredictsTheFilterAlongTheRoute) {
  const auto world = TestWorld(GraphKind::kDelaunay, 15, 7);
  GraphTrial trial(world, 3);
  std::unique_ptr<GraphStrategy> init = MakeReturnToNearest();
  RunStrategy(init.get(), &trial, 10);
  const EkfRouteUncertainty u(trial.ekf());
  EXPECT_DOUBLE_EQ(u.Trace(), trial.RobotTrace());
  for (int goal = 0; goal < world->graph.size(); ++goal) {
    if (goal == trial.current_node()) continue;
    const Route r = ShortestRoute(world->graph, trial.current_node(), goal);
    GraphTrial driven = trial;
    driven.DriveRoute(r.nodes);
    EXPECT_NEAR(TraceAlongRoute(world->graph, r.nodes, u), driven.RobotTrace(),
                0.25 * driven.RobotTrace())
        << "goal " << goal;
  }
}

TEST(MegerAStarTest, BudgetStartIsGoalAndUnreachable) {
  const PlaceGraph g = Detour();
  const BeaconUncertainty u(0.5, {{{5.0, 4.0}, 0.05}});
  MegerSearchOptions search;
  search.max_traversals = 1;
  const Route r = MegerAStar(g, 0, 1, u, Cost(0.1), search);
  EXPECT_TRUE(r.found);
  EXPECT_EQ(r.termination, RouteTermination::kBudgetExhausted);
  EXPECT_EQ(r.nodes.front(), 0);
  EXPECT_EQ(r.nodes.back(), 1);

  const Route same = MegerAStar(g, 2, 2, u, Cost(0.5));
  EXPECT_EQ(same.termination, RouteTermination::kStartIsGoal);
  EXPECT_EQ(same.nodes, std::vector<int>{2});
  EXPECT_DOUBLE_EQ(same.final_trace, 0.5);

  PlaceGraph cut = Detour();
  cut.nodes.push_back({30, 0});
  cut.edges.resize(4);
  const Route none = MegerAStar(cut, 0, 3, u, Cost(0.5));
  EXPECT_FALSE(none.found);
  EXPECT_EQ(none.termination, RouteTermination::kUnreachable);
  EXPECT_FALSE(ShortestRoute(cut, 0, 3).found);

  // Not through the beacon when it is not allowed.
  search = MegerSearchOptions();
  search.allowed_nodes = {true, true, false};
  EXPECT_EQ(MegerAStar(g, 0, 1, u, Cost(0.1), search).nodes, (std::vector<int>{0, 1}));
  // One route per node still finds the beacon.
  search = MegerSearchOptions();
  search.max_routes_per_node = 1;
  EXPECT_EQ(MegerAStar(g, 0, 1, u, Cost(0.1), search).nodes, (std::vector<int>{0, 2, 1}));
}

TEST(MegerAStarTest, RejectsBadOptionsAndNodes) {
  const PlaceGraph g = Detour();
  const BeaconUncertainty u(0.5, {});
  MegerCostOptions bad = Cost(1.5);
  EXPECT_TRUE(testing::ThrowsInputError([&] { MegerAStar(g, 0, 1, u, bad); }, {"alpha"}));
  bad = Cost(0.5);
  bad.max_uncertainty = 0.0;
  EXPECT_TRUE(testing::ThrowsInputError([&] { MegerAStar(g, 0, 1, u, bad); }, {"max_uncertainty"}));
  EXPECT_TRUE(
      testing::ThrowsInputError([&] { MegerAStar(g, 0, 7, u, Cost(0.5)); }, {"goal node 7"}));
  MegerSearchOptions search;
  search.allowed_nodes = {true, false, true};
  EXPECT_TRUE(
      testing::ThrowsInputError([&] { MegerAStar(g, 0, 1, u, Cost(0.5), search); }, {"allowed"}));
}

}  // namespace
}  // namespace sightline::exploration
