#include "exploration/planning/frontiers.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/exploration/planning/planning_fixtures.h"

namespace sightline::planning {
namespace {

using test::Box;
using test::Draw;
using test::Room;
using test::ToGrid;

// One 361-beam, 180-degree scan of 'map' from 'pose_map_laser' (ray cast,
// noise-free, 8 m), integrated into 'grid'.
void Scan(const OccupancyMap& map, const Pose2& pose_map_laser, grid::OccupancyGrid* grid) {
  constexpr int kBeams = 361;
  constexpr double kMaxRangeM = 8.0;
  std::vector<double> ranges(kBeams);
  for (int i = 0; i < kBeams; ++i) {
    ranges[i] = map.CastRay(pose_map_laser.translation(),
                            pose_map_laser.yaw - M_PI / 2 + i * M_PI / (kBeams - 1), kMaxRangeM);
  }
  grid->IntegrateScan(ranges, -M_PI / 2, M_PI / (kBeams - 1), kMaxRangeM, pose_map_laser);
}

TEST(IsFrontierCell, KnownFreeCellsNextToUnknownOnes) {
  grid::OccupancyGrid grid{grid::GridOptions{}};
  grid.AddLogOdds({0, 0}, -2.0f);
  grid.AddLogOdds({1, 0}, -2.0f);
  grid.AddLogOdds({2, 0}, 3.0f);
  grid.AddLogOdds({3, 0}, 0.0f);  // known, p = 0.5: neither free nor occupied
  EXPECT_TRUE(IsFrontierCell(grid, {0, 0}));
  EXPECT_TRUE(IsFrontierCell(grid, {1, 0}));   // unknown above and below
  EXPECT_FALSE(IsFrontierCell(grid, {2, 0}));  // occupied
  EXPECT_TRUE(IsFrontierCell(grid, {3, 0}));   // observed, not a wall, next to unknown
  EXPECT_FALSE(IsFrontierCell(grid, {5, 5}));  // unknown
  for (int y = -1; y <= 1; ++y) {
    for (int x = -1; x <= 1; ++x) grid.AddLogOdds({x + 10, y}, -2.0f);
  }
  EXPECT_FALSE(IsFrontierCell(grid, {10, 0}));  // surrounded by known cells
  EXPECT_TRUE(IsFrontierCell(grid, {11, 0}));
  // A cell seen once at the edge of the laser's reach (one miss: p = 0.4) is
  // known but not yet free; it still borders the unknown.
  grid.AddLogOdds({30, 0}, -0.405f);
  EXPECT_TRUE(IsFrontierCell(grid, {30, 0}));
}

TEST(FindFrontiers, HalfScannedRoomFrontierLiesOnTheKnownUnknownBoundary) {
  // An 8 m x 6 m room scanned once from its centre looking along +x: the
  // 180-degree scan sees the half x > 4.02; the frontier is the line x = 4.02
  // across the room, where the beams at +-90 degrees ran.
  const OccupancyMap map = Room(8.0, 6.0);
  grid::OccupancyGrid grid{grid::GridOptions{}};
  const Pose2 laser(4.02, 3.02, 0.0);
  Scan(map, laser, &grid);
  const CostMap costmap(grid, {});
  const std::vector<FrontierCluster> frontiers = FindFrontiers(grid, costmap, {});
  ASSERT_FALSE(frontiers.empty());
  double total_m = 0.0, min_y = 1e9, max_y = -1e9;
  for (size_t i = 0; i < frontiers.size(); ++i) {
    const FrontierCluster& f = frontiers[i];
    EXPECT_EQ(f.id, static_cast<int>(i));
    EXPECT_GE(f.size_m, 0.5);
    EXPECT_NEAR(f.size_m, f.cells.size() * grid.resolution_m(), 1e-12);
    for (const Eigen::Vector2d& c : f.cells) {
      EXPECT_TRUE(IsFrontierCell(grid, grid.WorldToCell(c))) << c.transpose();
      EXPECT_NEAR(c.x(), laser.x, 0.1) << c.transpose();
      min_y = std::min(min_y, c.y());
      max_y = std::max(max_y, c.y());
    }
    EXPECT_NEAR(f.centroid.x(), laser.x, 0.1);
    EXPECT_TRUE(costmap.Traversable(f.goal));
    EXPECT_NEAR(f.goal.x(), laser.x, 0.1);
    total_m += f.size_m;
  }
  // It spans the room (5.9 m between the walls).
  EXPECT_LT(min_y, 0.5);
  EXPECT_GT(max_y, 5.5);
  EXPECT_GT(total_m, 5.0);
  std::cout << frontiers.size() << " clusters, " << total_m << " m of frontier\n";

  // Looking back along -x completes the room: no frontier worth a trip.
  Scan(map, Pose2(laser.x, laser.y, M_PI), &grid);
  const CostMap full(grid, {});
  EXPECT_TRUE(FindFrontiers(grid, full, {}).empty());
}

TEST(FindFrontiers, ClustersBelowTheMinimumSizeAreDropped) {
  // A walled 4 m x 4 m room, all known but for two unknown holes: 2 x 2
  // cells (a frontier of 8 cells, 0.4 m) and 5 x 5 cells (20 cells, 1.0 m).
  OccupancyMap map = Room(4.0, 4.0);
  Draw(&map, {1.0, 1.0, 1.1, 1.1}, OccupancyMap::kUnknown);
  Draw(&map, {2.5, 2.5, 2.75, 2.75}, OccupancyMap::kUnknown);
  const grid::OccupancyGrid grid = ToGrid(map);
  const CostMap costmap(grid, {});
  const std::vector<FrontierCluster> big = FindFrontiers(grid, costmap, {});
  ASSERT_EQ(big.size(), 1u);
  EXPECT_EQ(big[0].cells.size(), 20u);
  EXPECT_NEAR(big[0].size_m, 1.0, 1e-12);
  EXPECT_NEAR((big[0].centroid - Eigen::Vector2d(2.625, 2.625)).norm(), 0.0, 1e-9);
  // The goal is a frontier cell nearest the centroid: a side's middle.
  EXPECT_NEAR((big[0].goal - big[0].centroid).norm(), 0.15, 1e-9);
  FrontierOptions small;
  small.min_cluster_size_m = 0.3;
  const std::vector<FrontierCluster> both = FindFrontiers(grid, costmap, small);
  ASSERT_EQ(both.size(), 2u);
  EXPECT_EQ(both[0].cells.size(), 8u);  // scan order: the lower hole first
  EXPECT_NEAR((both[0].centroid - Eigen::Vector2d(1.05, 1.05)).norm(), 0.0, 1e-9);
  EXPECT_EQ(both[1].id, 1);
}

TEST(FindFrontiers, GoalsAreTraversableOrTheClusterIsDropped) {
  // A walled room [0, 4] x [0, 4] with three ways into unknown space:
  //  - a 2 m opening in the top wall (x in [1, 3]): its frontier cells are
  //    traversable, one of them is the goal;
  //  - a 0.45 m doorway in the left wall (y in [2.8, 3.25]): too narrow to
  //    stand in, but the room cell 0.33 m inside is within robot radius +
  //    margin (0.55 m), so that is the goal;
  //  - a 0.4 m slot through the right wall, 1.4 m deep: nowhere near its
  //    frontier may the robot stand, so it is dropped.
  OccupancyMap map = Room(8.0, 4.0, {{4.0, 0.0, 4.1, 4.0}});
  Draw(&map, {4.1, 0.0, 8.0, 4.0}, OccupancyMap::kUnknown);
  Draw(&map, {4.0, 1.7, 5.5, 2.3}, 100);
  Draw(&map, {4.0, 1.8, 5.5, 2.2}, 0);
  Draw(&map, {1.0, 3.9, 3.0, 4.0}, 0);
  Draw(&map, {0.0, 2.8, 0.1, 3.25}, 0);
  const grid::OccupancyGrid grid = ToGrid(map);
  const CostMap costmap(grid, {});
  FrontierOptions options;
  options.min_cluster_size_m = 0.3;
  const std::vector<FrontierCluster> frontiers = FindFrontiers(grid, costmap, options);
  ASSERT_EQ(frontiers.size(), 2u);
  const FrontierCluster& doorway = frontiers[0];
  const FrontierCluster& opening = frontiers[1];
  EXPECT_EQ(doorway.cells.size(), 9u);
  EXPECT_NEAR(doorway.centroid.x(), 0.025, 1e-9);
  EXPECT_TRUE(costmap.Traversable(doorway.goal));
  for (const Eigen::Vector2d& c : doorway.cells) EXPECT_FALSE(costmap.Traversable(c));
  EXPECT_LE((doorway.goal - Eigen::Vector2d(0.025, 3.025)).norm(), 0.55);
  EXPECT_GE(test::DistanceToOccupied(grid, doorway.goal, 1.0), 0.25);
  EXPECT_EQ(opening.cells.size(), 40u);
  EXPECT_NEAR(opening.centroid.y(), 3.975, 1e-9);
  EXPECT_TRUE(costmap.Traversable(opening.goal));
  EXPECT_NEAR((opening.goal - opening.centroid).norm(), 0.025, 1e-9);
  // With the slot's cells traversable for a point robot, it is kept.
  CostMapOptions point;
  point.robot_radius_m = 0.0;
  EXPECT_EQ(FindFrontiers(grid, CostMap(grid, point), options).size(), 3u);
}

TEST(FindFrontiers, FreeCellsBehindAWallAreNoFrontierOfTheNearSide) {
  // A room [0, 4] x [0, 4] whose right wall (x 4.0-4.1) has a band of free
  // cells behind it (x 4.1-4.2, y 1-3), next to unknown space: what pose
  // noise leaves where beams graze a wall. The room's cells 0.4 m from the
  // band are within robot radius + margin, but the wall stands between: the
  // unknown behind it cannot be seen from there, so there is no goal.
  OccupancyMap map = Room(8.0, 4.0, {{4.0, 0.0, 4.1, 4.0}});
  Draw(&map, {4.1, 0.0, 8.0, 4.0}, OccupancyMap::kUnknown);
  Draw(&map, {4.11, 1.0, 4.2, 3.0}, 0);
  const grid::OccupancyGrid grid = ToGrid(map);
  FrontierOptions options;
  options.min_cluster_size_m = 0.3;
  EXPECT_TRUE(FindFrontiers(grid, CostMap(grid, {}), options).empty());
  // The band is a frontier cluster: a point robot may stand in it.
  CostMapOptions point;
  point.robot_radius_m = 0.0;
  const std::vector<FrontierCluster> band = FindFrontiers(grid, CostMap(grid, point), options);
  ASSERT_EQ(band.size(), 1u);
  EXPECT_GT(band[0].centroid.x(), 4.1);
  // A gap in the wall next to the band lets the near side see it.
  Draw(&map, {4.0, 1.8, 4.1, 2.2}, 0);
  const grid::OccupancyGrid gap = ToGrid(map);
  const std::vector<FrontierCluster> seen = FindFrontiers(gap, CostMap(gap, {}), options);
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_LT(seen[0].goal.x(), 4.0);
}

TEST(FindFrontiers, EmptyGridHasNoneAndBadOptionsThrow) {
  const grid::OccupancyGrid grid = ToGrid(Room(2.0, 2.0));
  const CostMap costmap(grid, {});
  const grid::OccupancyGrid empty{grid::GridOptions{}};
  EXPECT_TRUE(FindFrontiers(empty, costmap, {}).empty());
  FrontierOptions bad;
  bad.min_cluster_size_m = -1.0;
  EXPECT_TRUE(testing::ThrowsInputError([&] { FindFrontiers(grid, costmap, bad); },
                                        {"min_cluster_size_m"}));
}

}  // namespace
}  // namespace sightline::planning
