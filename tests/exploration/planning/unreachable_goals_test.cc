#include "exploration/planning/unreachable_goals.h"

#include <gtest/gtest.h>

#include "exploration/planning/frontiers.h"
#include "exploration/planning/grid_planner.h"
#include "tests/exploration/planning/planning_fixtures.h"

namespace sightline::planning {
namespace {

TEST(UnreachableGoals, ContainsPointsWithinTheRadius) {
  UnreachableGoals goals(0.5);
  EXPECT_FALSE(goals.Contains({0.0, 0.0}));
  goals.Add({1.0, 2.0});
  goals.Add({NAN, 0.0});  // ignored
  EXPECT_EQ(goals.size(), 1u);
  EXPECT_TRUE(goals.Contains({1.0, 2.0}));
  EXPECT_TRUE(goals.Contains({1.3, 2.4}));  // 0.5 m away
  EXPECT_FALSE(goals.Contains({1.31, 2.4}));
  goals.Clear();
  EXPECT_FALSE(goals.Contains({1.0, 2.0}));
  EXPECT_TRUE(testing::ThrowsInputError([] { UnreachableGoals(-1.0); }, {"radius_m"}));
}

TEST(UnreachableGoals, TheRobotNeverOscillatesBetweenTwoUnreachableFrontiers) {
  // Two walled-off pockets (seen through windows, say) each hold an unknown
  // patch, so each has a frontier with a traversable goal that no path
  // reaches. A nearest-frontier explorer that remembers failures tries each
  // once and then stops; without the memory it would pick the same nearest
  // frontier forever.
  OccupancyMap map = test::Room(10.0, 6.0, {{6.0, 0.5, 9.0, 2.5}, {6.0, 3.5, 9.0, 5.5}});
  for (double y0 : {0.5, 3.5}) {
    test::Draw(&map, {6.1, y0 + 0.1, 8.9, y0 + 1.9}, 0);
    test::Draw(&map, {7.3, y0 + 0.8, 7.7, y0 + 1.2}, OccupancyMap::kUnknown);
  }
  const grid::OccupancyGrid grid = test::ToGrid(map);
  const CostMap costmap(grid, {});
  const Eigen::Vector2d robot(2.0, 3.2);
  UnreachableGoals unreachable(0.5);
  std::vector<Eigen::Vector2d> tried;
  for (int decision = 0; decision < 10; ++decision) {
    const std::vector<FrontierCluster> frontiers = FindFrontiers(grid, costmap, {});
    ASSERT_EQ(frontiers.size(), 2u);
    const FrontierCluster* nearest = nullptr;
    for (const FrontierCluster& f : frontiers) {
      if (unreachable.Contains(f.goal)) continue;
      if (nearest == nullptr || (f.goal - robot).norm() < (nearest->goal - robot).norm()) {
        nearest = &f;
      }
    }
    if (nearest == nullptr) break;
    tried.push_back(nearest->goal);
    PlanStatus status;
    ASSERT_TRUE(costmap.Traversable(nearest->goal));
    EXPECT_FALSE(PlanPath(costmap, robot, nearest->goal, {}, &status).has_value());
    EXPECT_EQ(status, PlanStatus::kNoPath);
    unreachable.Add(nearest->goal);
  }
  ASSERT_EQ(tried.size(), 2u);
  EXPECT_GT((tried[0] - tried[1]).norm(), 2.0);
}

}  // namespace
}  // namespace sightline::planning
