// The graph worlds of Meger et al. 2008, Sec. V-B: seeded, connected, the
// edges of each kind (complete, Delaunay, hospital: visible and drivable),
// and a camera at every node that sees the robot's target there.
#include "exploration/graph/graph_world.h"

#include <gtest/gtest.h>

#include <deque>
#include <set>

#include "exploration/graph/delaunay.h"
#include "frontends/sim/simulator.h"
#include "tests/exploration/graph/graph_fixtures.h"
#include "tests/support/test_support.h"

namespace sightline::exploration {
namespace {

GraphWorld Make(GraphKind kind, int n, uint64_t seed) {
  GraphWorldOptions o;
  o.kind = kind;
  o.num_nodes = n;
  return GenerateGraphWorld(o, seed, &TestHospital());
}

std::set<std::pair<int, int>> UndirectedEdges(const PlaceGraph& g) {
  std::set<std::pair<int, int>> edges;
  for (int v = 0; v < g.size(); ++v) {
    for (const PlaceGraph::Edge& e : g.edges[static_cast<size_t>(v)]) {
      edges.insert({std::min(v, e.to), std::max(v, e.to)});
    }
  }
  return edges;
}

bool Connected(const PlaceGraph& g) {
  std::vector<bool> seen(static_cast<size_t>(g.size()), false);
  std::deque<int> queue = {0};
  seen[0] = true;
  int count = 0;
  while (!queue.empty()) {
    const int v = queue.front();
    queue.pop_front();
    ++count;
    for (const PlaceGraph::Edge& e : g.edges[static_cast<size_t>(v)]) {
      if (!seen[static_cast<size_t>(e.to)]) {
        seen[static_cast<size_t>(e.to)] = true;
        queue.push_back(e.to);
      }
    }
  }
  return count == g.size();
}

class GraphWorldKindTest : public ::testing::TestWithParam<GraphKind> {};

TEST_P(GraphWorldKindTest, IsSeededConnectedAndBidirectional) {
  for (const int n : {5, 20, 35}) {
    SCOPED_TRACE(std::string(GraphKindName(GetParam())) + " n " + std::to_string(n));
    const GraphWorld a = Make(GetParam(), n, 11);
    const GraphWorld b = Make(GetParam(), n, 11);
    const GraphWorld c = Make(GetParam(), n, 12);
    ASSERT_EQ(a.graph.size(), n);
    EXPECT_EQ(a.world.cameras.size(), static_cast<size_t>(n));
    EXPECT_EQ(a.graph.nodes, b.graph.nodes);
    EXPECT_EQ(UndirectedEdges(a.graph), UndirectedEdges(b.graph));
    EXPECT_NE(a.graph.nodes, c.graph.nodes);
    EXPECT_TRUE(Connected(a.graph));
    for (int v = 0; v < n; ++v) {
      for (int w = v + 1; w < n; ++w) {
        EXPECT_GE(
            (a.graph.nodes[static_cast<size_t>(v)] - a.graph.nodes[static_cast<size_t>(w)]).norm(),
            GraphWorldOptions().min_separation_m);
      }
      for (const PlaceGraph::Edge& e : a.graph.edges[static_cast<size_t>(v)]) {
        const PlaceGraph::Edge* back = a.graph.FindEdge(e.to, v);
        ASSERT_NE(back, nullptr);
        EXPECT_DOUBLE_EQ(back->length_m, e.length_m);
        // The path runs from this node to the other, a pose per odometry step.
        const auto& poses = e.path.poses_map_robot;
        ASSERT_GE(poses.size(), 2u);
        EXPECT_LT((poses.front().translation() - a.graph.nodes[static_cast<size_t>(v)]).norm(),
                  1e-9);
        EXPECT_LT((poses.back().translation() - a.graph.nodes[static_cast<size_t>(e.to)]).norm(),
                  1e-9);
        EXPECT_NEAR(e.path.LengthM(), e.length_m, 1e-9);
        EXPECT_EQ(poses.size(), static_cast<size_t>(std::ceil(e.length_m / 5.0 - 1e-9)) + 1);
      }
    }
    EXPECT_EQ(a.world.start_pose_map_robot.translation(), a.graph.nodes[0]);
  }
}

INSTANTIATE_TEST_SUITE_P(Kinds, GraphWorldKindTest,
                         ::testing::Values(GraphKind::kComplete, GraphKind::kDelaunay,
                                           GraphKind::kHospital),
                         [](const auto& kind) { return std::string(GraphKindName(kind.param)); });

TEST(GraphWorldTest, EdgesOfEachKind) {
  const GraphWorld complete = Make(GraphKind::kComplete, 12, 3);
  EXPECT_EQ(UndirectedEdges(complete.graph).size(), 12u * 11u / 2u);
  const GraphWorld delaunay = Make(GraphKind::kDelaunay, 12, 3);
  const auto expected = DelaunayEdges(delaunay.graph.nodes);
  const std::set<std::pair<int, int>> expected_set(expected.begin(), expected.end());
  EXPECT_EQ(UndirectedEdges(delaunay.graph), expected_set);
  // Free-space worlds hold one node per area_per_node_m2 of floor.
  const GraphWorldOptions o;
  const double side = std::sqrt(12 * o.area_per_node_m2);
  for (const Eigen::Vector2d& p : delaunay.graph.nodes) {
    EXPECT_GE(p.minCoeff(), 0.0);
    EXPECT_LE(p.maxCoeff(), side);
  }
}

TEST(GraphWorldTest, HospitalEdgesHaveLineOfSightAndRoomForTheRobot) {
  const HospitalMap& h = TestHospital();
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    const GraphWorld w = Make(GraphKind::kHospital, 25, seed);
    for (int v = 0; v < w.graph.size(); ++v) {
      const Eigen::Vector2d p = w.graph.nodes[static_cast<size_t>(v)];
      EXPECT_TRUE(h.map->IsFreeAt(p));
      for (const PlaceGraph::Edge& e : w.graph.edges[static_cast<size_t>(v)]) {
        const Eigen::Vector2d q = w.graph.nodes[static_cast<size_t>(e.to)];
        EXPECT_TRUE(h.map->LineOfSight(p, q)) << v << " -> " << e.to;
        EXPECT_TRUE(Drivable(*h.drivable, p, q)) << v << " -> " << e.to;
      }
      // Every drivable cell keeps the robot's disc in free space.
      for (double dx = -0.3; dx <= 0.3; dx += 0.05) {
        for (double dy = -0.3; dy <= 0.3; dy += 0.05) {
          if (std::hypot(dx, dy) > 0.25) continue;
          EXPECT_TRUE(h.map->IsFreeAt(p + Eigen::Vector2d(dx, dy)));
        }
      }
    }
    // The triangulated edges that are visible are all there.
    for (const auto& [a, b] : DelaunayEdges(w.graph.nodes)) {
      if (Drivable(*h.drivable, w.graph.nodes[static_cast<size_t>(a)],
                   w.graph.nodes[static_cast<size_t>(b)])) {
        EXPECT_NE(w.graph.FindEdge(a, b), nullptr) << a << " - " << b;
      }
    }
  }
}

TEST(GraphWorldTest, EveryCameraSeesAtLeastTwoTagsAtItsNodeWhateverTheHeading) {
  for (const GraphKind kind : {GraphKind::kComplete, GraphKind::kHospital}) {
    const GraphWorld w = Make(kind, 10, 5);
    for (int v = 0; v < w.graph.size(); ++v) {
      for (int k = 0; k < 8; ++k) {
        World probe = w.world;
        const Eigen::Vector2d p = w.graph.nodes[static_cast<size_t>(v)];
        probe.start_pose_map_robot = Pose2(p.x(), p.y(), k * M_PI / 4 + 0.1);
        sim::SimulatorOptions o;
        o.simulate_laser = false;
        sim::Simulator simulator(probe, o, 1);
        int tags = 0;
        for (const TargetDetection& d : simulator.SimulateDetections()) {
          tags += d.camera_id == w.world.cameras[static_cast<size_t>(v)].id ? 1 : 0;
        }
        EXPECT_GE(tags, 2) << GraphKindName(kind) << " node " << v << " heading " << k;
      }
    }
  }
}

TEST(GraphWorldTest, RejectsBadOptions) {
  GraphWorldOptions o;
  o.num_nodes = 1;
  EXPECT_TRUE(testing::ThrowsInputError([&] { GenerateGraphWorld(o, 1); }, {"num_nodes"}));
  o = GraphWorldOptions();
  o.kind = GraphKind::kHospital;
  EXPECT_TRUE(testing::ThrowsInputError([&] { GenerateGraphWorld(o, 1); }, {"hospital map"}));
  o = GraphWorldOptions();
  o.min_separation_m = 50.0;  // no room for ten nodes 50 m apart in 500 m^2
  o.max_attempts = 3;
  EXPECT_TRUE(testing::ThrowsInputError([&] { GenerateGraphWorld(o, 1); }, {"3 attempts"}));
}

}  // namespace
}  // namespace sightline::exploration
