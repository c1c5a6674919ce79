// The graph exploration strategies of Meger et al. 2008 (Sec. III, V-D):
// every strategy visits every node; depth-first travels least and
// return-to-origin most; relocalizing leaves a more certain map.
#include "exploration/graph/strategies.h"

#include <gtest/gtest.h>

#include <map>

#include "estimation/geometry/parallel.h"
#include "exploration/graph/meger2008_suite.h"
#include "tests/exploration/graph/graph_fixtures.h"
#include "tests/support/test_support.h"

namespace sightline::exploration {
namespace {

const std::vector<std::string> kStrategies = {"dfs", "return-to-origin", "return-to-nearest",
                                              "astar"};

TrialResult Explore(const std::string& name, std::shared_ptr<const GraphWorld> world, uint64_t seed,
                    StrategyStats* stats = nullptr) {
  GraphTrial trial(std::move(world), seed);
  std::unique_ptr<GraphStrategy> s = MakeGraphStrategy(name, 0.5, MegerSearchOptions());
  RunStrategy(s.get(), &trial);
  if (stats != nullptr) *stats = s->stats();
  return trial.Result();
}

TEST(GraphStrategiesTest, BreadthFirstOrderReachesEachNodeFromAnEarlierOne) {
  const auto world = TestWorld(GraphKind::kDelaunay, 20, 4);
  const std::vector<int> order = BreadthFirstOrder(world->graph, 0);
  ASSERT_EQ(order.size(), 20u);
  EXPECT_EQ(order.front(), 0);
  std::vector<bool> seen(20, false);
  seen[0] = true;
  for (size_t i = 1; i < order.size(); ++i) {
    bool linked = false;
    for (const PlaceGraph::Edge& e : world->graph.edges[static_cast<size_t>(order[i])]) {
      linked = linked || seen[static_cast<size_t>(e.to)];
    }
    EXPECT_TRUE(linked) << order[i];
    EXPECT_FALSE(seen[static_cast<size_t>(order[i])]);
    seen[static_cast<size_t>(order[i])] = true;
  }
}

TEST(GraphStrategiesTest, EveryStrategyVisitsEveryNodeAndMapsEveryCamera) {
  for (const GraphKind kind : {GraphKind::kComplete, GraphKind::kDelaunay, GraphKind::kHospital}) {
    const auto world = TestWorld(kind, 12, 2);
    for (const std::string& name : kStrategies) {
      SCOPED_TRACE(std::string(GraphKindName(kind)) + " " + name);
      StrategyStats stats;
      const TrialResult r = Explore(name, world, 5, &stats);
      EXPECT_EQ(r.nodes_visited, 12);
      EXPECT_EQ(r.cameras_mapped, 12);
      ASSERT_FALSE(r.steps.empty());
      EXPECT_EQ(r.steps.front().node, 0);
      EXPECT_DOUBLE_EQ(r.steps.back().distance_m, r.distance_m);
      EXPECT_EQ(static_cast<int>(r.steps.size()), r.edges_driven + 1);
      int new_nodes = 0;
      for (const TrialStep& s : r.steps) new_nodes += s.new_node;
      EXPECT_EQ(new_nodes, 12);
      EXPECT_TRUE(r.steps.back().new_node) << "explorations end at the last new node";
      EXPECT_GT(r.final_map_sqrt_trace, 0.0);
      EXPECT_LT(r.camera_position_error_mean_m, 2.0);
      if (name == "astar") {
        EXPECT_EQ(stats.planner_calls, 11);
        EXPECT_GT(stats.traversals, 0);
      }
    }
  }
}

TEST(GraphStrategiesTest, DepthFirstTravelsLeastReturnToOriginMostAndRelocalizingMapsBetter) {
  std::map<std::string, double> distance, map_uncertainty;
  int runs = 0;
  for (const GraphKind kind : {GraphKind::kComplete, GraphKind::kDelaunay, GraphKind::kHospital}) {
    for (uint64_t seed = 1; seed <= 3; ++seed) {
      const auto world = TestWorld(kind, 15, seed);
      std::map<std::string, TrialResult> r;
      for (const std::string& name : kStrategies) r[name] = Explore(name, world, seed);
      // On every world.
      EXPECT_LT(r["dfs"].distance_m, r["return-to-origin"].distance_m);
      EXPECT_LT(r["return-to-nearest"].distance_m, r["return-to-origin"].distance_m);
      for (const std::string& name : kStrategies) {
        distance[name] += r[name].distance_m;
        map_uncertainty[name] += r[name].final_map_sqrt_trace;
      }
      ++runs;
    }
  }
  for (const std::string& name : kStrategies) {
    std::cout << name << ": distance " << distance[name] / runs << " m, map sqrt(trace) "
              << map_uncertainty[name] / runs << "\n";
  }
  for (const std::string name : {"return-to-origin", "return-to-nearest", "astar"}) {
    EXPECT_LT(distance["dfs"], distance[name]) << name;
    EXPECT_LT(map_uncertainty[name], map_uncertainty["dfs"]) << name;
  }
}

TEST(GraphStrategiesTest, SameSeedSameRunWhateverTheThreads) {
  Meger2008Options o;
  o.sizes = {8};
  o.instance_seeds = {1, 2, 3};
  const std::vector<Meger2008Task> tasks = Meger2008Tasks(o);
  ASSERT_EQ(tasks.size(), 15u);
  const auto run = [&](int threads) {
    std::vector<Meger2008TaskResult> out(tasks.size());
    ParallelFor(static_cast<int>(tasks.size()), threads, [&](int i) {
      out[static_cast<size_t>(i)] =
          RunMeger2008Task(o, tasks[static_cast<size_t>(i)], &TestHospital());
    });
    return out;
  };
  const auto one = run(1), two = run(2);
  for (size_t i = 0; i < tasks.size(); ++i) {
    ASSERT_EQ(one[i].single_path.size(), two[i].single_path.size());
    for (size_t k = 0; k < one[i].single_path.size(); ++k) {
      EXPECT_EQ(one[i].single_path[k].route, two[i].single_path[k].route);
      EXPECT_EQ(one[i].single_path[k].final_robot_trace, two[i].single_path[k].final_robot_trace);
    }
    ASSERT_EQ(one[i].exploration.size(), two[i].exploration.size());
    for (size_t k = 0; k < one[i].exploration.size(); ++k) {
      EXPECT_EQ(one[i].exploration[k].result.distance_m, two[i].exploration[k].result.distance_m);
      EXPECT_EQ(one[i].exploration[k].result.final_map_sqrt_trace,
                two[i].exploration[k].result.final_map_sqrt_trace);
    }
  }
}

TEST(GraphStrategiesTest, UnknownStrategyAndRoutesThatDoNotStartAtTheRobot) {
  EXPECT_TRUE(testing::ThrowsInputError([] { MakeGraphStrategy("spiral", 0.5, {}); }, {"spiral"}));
  const auto world = TestWorld(GraphKind::kDelaunay, 6, 1);
  GraphTrial trial(world, 1);
  EXPECT_TRUE(testing::ThrowsInputError([&] { trial.DriveRoute({3, 0}); }, {"starts at node 3"}));
}

}  // namespace
}  // namespace sightline::exploration
