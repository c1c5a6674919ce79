#include "exploration/planning/costmap.h"

#include <gtest/gtest.h>

#include <cmath>

#include "estimation/geometry/random.h"
#include "tests/exploration/planning/planning_fixtures.h"

namespace sightline::planning {
namespace {

using test::Box;
using test::Room;
using test::ToGrid;

constexpr double kFreeP = 0.11920292202211755;  // logistic(-2), the grid's lower clamp

// Brute-force square-to-square distance from planning cell 'c' to the
// nearest occupied map cell (+inf without any).
double BruteClearance(const CostMap& costmap, const grid::OccupancyGrid& grid, const CellIndex& c) {
  const double res = costmap.resolution_m(), map_res = grid.resolution_m();
  const Eigen::Vector2d lo = costmap.geometry().origin_m + res * Eigen::Vector2d(c.x, c.y);
  const Eigen::Vector2d hi = lo + Eigen::Vector2d(res, res);
  CellIndex min, max;
  grid.Bounds(&min, &max);
  double best = std::numeric_limits<double>::infinity();
  for (int y = min.y; y <= max.y; ++y) {
    for (int x = min.x; x <= max.x; ++x) {
      if (!grid.IsOccupied({x, y})) continue;
      const Eigen::Vector2d olo = map_res * Eigen::Vector2d(x, y);
      const Eigen::Vector2d ohi = olo + Eigen::Vector2d(map_res, map_res);
      const Eigen::Vector2d gap = (olo - hi).cwiseMax(lo - ohi).cwiseMax(Eigen::Vector2d::Zero());
      best = std::min(best, gap.norm());
    }
  }
  return best;
}

TEST(CostMap, EmptyGridThrowsInputError) {
  const grid::OccupancyGrid empty{grid::GridOptions{}};
  EXPECT_TRUE(testing::ThrowsInputError([&] { CostMap(empty, {}); }, {"no known cell"}));
}

TEST(CostMap, InvalidOptionsThrowInputError) {
  const grid::OccupancyGrid grid = ToGrid(Room(2.0, 2.0));
  CostMapOptions bad;
  bad.resolution_m = 0.0;
  EXPECT_TRUE(testing::ThrowsInputError([&] { CostMap(grid, bad); }, {"resolution_m"}));
  bad = CostMapOptions();
  bad.robot_radius_m = -0.1;
  EXPECT_TRUE(testing::ThrowsInputError([&] { CostMap(grid, bad); }, {"robot_radius_m"}));
  bad = CostMapOptions();
  bad.inflation_decay_per_m = NAN;
  EXPECT_TRUE(testing::ThrowsInputError([&] { CostMap(grid, bad); }, {"inflation_decay_per_m"}));
}

TEST(CostMap, ClassifiesPlanningCellsFromTheMapCellsTheyCover) {
  grid::OccupancyGrid grid{grid::GridOptions{}};  // 5 cm cells
  grid.AddLogOdds({0, 0}, -2.0f);                 // one free map cell of planning cell (0, 0)
  grid.AddLogOdds({2, 0}, -2.0f);                 // planning cell (1, 0): free and occupied
  grid.AddLogOdds({3, 1}, 3.5f);
  grid.AddLogOdds({5, 1}, 0.2f);  // planning cell (2, 0): known, neither free nor occupied
  CostMapOptions options;
  options.resolution_m = 0.12;  // rounds to 2 map cells
  options.margin_m = 0.2;
  const CostMap costmap(grid, options);
  EXPECT_EQ(costmap.map_cells_per_cell(), 2);
  EXPECT_DOUBLE_EQ(costmap.resolution_m(), 0.1);
  const auto at = [&](double x, double y) { return costmap.WorldToCell({x, y}); };
  EXPECT_EQ(costmap.Class(at(0.05, 0.05)), CostMap::CellClass::kFree);
  EXPECT_EQ(costmap.Class(at(0.15, 0.05)), CostMap::CellClass::kOccupied);
  EXPECT_EQ(costmap.Class(at(0.25, 0.05)), CostMap::CellClass::kFree);
  EXPECT_EQ(costmap.Class(at(0.05, 0.15)), CostMap::CellClass::kUnknown);
  EXPECT_EQ(costmap.Class(at(-5.0, -5.0)), CostMap::CellClass::kUnknown);  // outside
  // Planning cells align with multiples of 2 map cells; the area covers the
  // known cells plus the margin plus the never-traversable border ring.
  EXPECT_NEAR(std::remainder(costmap.geometry().origin_m.x(), 0.1), 0.0, 1e-9);
  EXPECT_LE(costmap.geometry().origin_m.x(), -0.2 - 0.1 + 1e-9);
  EXPECT_GE(costmap.CellCenter({costmap.width() - 1, 0}).x(), 0.3 + 0.2);
}

TEST(CostMap, ClearanceIsTheExactSquareToSquareDistance) {
  // Random occupied cells in a free 3 m x 3 m area, planning cells of 1, 2
  // and 3 map cells: the distance transform equals the brute force.
  Rng rng(17);
  for (double resolution : {0.05, 0.1, 0.15}) {
    grid::OccupancyGrid grid{grid::GridOptions{}};
    for (int y = 0; y < 60; ++y) {
      for (int x = 0; x < 60; ++x) grid.AddLogOdds({x, y}, -2.0f);
    }
    for (int i = 0; i < 12; ++i) {
      grid.AddLogOdds({static_cast<int>(rng.Uniform(0, 60)), static_cast<int>(rng.Uniform(0, 60))},
                      5.0f);
    }
    CostMapOptions options;
    options.resolution_m = resolution;
    options.margin_m = 0.3;
    const CostMap costmap(grid, options);
    int checked = 0;
    for (int y = 0; y < costmap.height(); ++y) {
      for (int x = 0; x < costmap.width(); ++x) {
        const double expected = BruteClearance(costmap, grid, {x, y});
        ASSERT_NEAR(costmap.Clearance({x, y}), expected, 1e-5)
            << "cell " << x << " " << y << " at resolution " << resolution;
        ++checked;
      }
    }
    EXPECT_GT(checked, 400);
  }
}

TEST(CostMap, LethalExactlyWithinTheRobotRadius) {
  const grid::OccupancyGrid grid =
      ToGrid(Room(4.0, 3.0, {{1.0, 1.0, 1.6, 1.2}, {2.5, 0.0, 2.55, 2.0}}));
  for (double radius : {0.0, 0.25, 0.4}) {
    CostMapOptions options;
    options.robot_radius_m = radius;
    const CostMap costmap(grid, options);
    int traversable = 0;
    for (int y = 1; y + 1 < costmap.height(); ++y) {
      for (int x = 1; x + 1 < costmap.width(); ++x) {
        const CellIndex c{x, y};
        const bool free = costmap.Class(c) == CostMap::CellClass::kFree;
        ASSERT_EQ(costmap.Traversable(c), free && costmap.Clearance(c) >= radius) << x << " " << y;
        if (!costmap.Traversable(c)) continue;
        ++traversable;
        // Every point of a traversable cell keeps the radius from every
        // occupied map cell: check its centre and its corners.
        const Eigen::Vector2d centre = costmap.CellCenter(c);
        for (const Eigen::Vector2d& offset :
             {Eigen::Vector2d(0, 0), Eigen::Vector2d(0.05, 0.05), Eigen::Vector2d(-0.05, 0.05),
              Eigen::Vector2d(0.05, -0.05), Eigen::Vector2d(-0.05, -0.05)}) {
          ASSERT_GE(test::DistanceToOccupied(grid, centre + offset, 1.0), radius - 1e-9);
        }
      }
    }
    EXPECT_GT(traversable, 100);
  }
}

TEST(CostMap, CostGrowsWithOccupancyProbabilityAndClosenessToObstacles) {
  // A 6 m x 3 m room; walk away from its left wall along y = 1.5.
  OccupancyMap map = Room(6.0, 3.0);
  grid::OccupancyGrid grid = ToGrid(map);
  // One cell at p = 0.4 (known, still free) at x = 4.5.
  grid.AddLogOdds(grid.WorldToCell({4.52, 1.52}), 1.6f);
  CostMapOptions options;
  const CostMap costmap(grid, options);
  const double r = options.robot_radius_m, a = options.inflation_decay_per_m;
  const double m = options.inflation_radius_m, tail = std::exp(-a * m);
  double previous = std::numeric_limits<double>::infinity();
  int inflated = 0;
  for (double x = 0.05; x < 2.0; x += 0.1) {
    const CellIndex c = costmap.WorldToCell({x, 1.55});
    if (!costmap.Traversable(c)) continue;
    const double d = costmap.Clearance(c);
    double expected = 1.0 + options.occupancy_cost_weight * kFreeP;
    if (d < r + m) {
      expected += options.inflation_cost_weight * (std::exp(-a * (d - r)) - tail) / (1.0 - tail);
      ++inflated;
    }
    EXPECT_NEAR(costmap.Cost(c), expected, 1e-5) << "x " << x << " clearance " << d;
    EXPECT_LE(costmap.Cost(c), previous);
    previous = costmap.Cost(c);
  }
  EXPECT_GE(inflated, 4);
  EXPECT_NEAR(costmap.min_cost(), 1.0 + options.occupancy_cost_weight * kFreeP, 1e-6);
  // Far from walls, the uncertain cell costs more (1 + w * 0.401).
  const double p = 1.0 / (1.0 + std::exp(-(-2.0 + 1.6)));
  EXPECT_NEAR(costmap.Cost(Eigen::Vector2d(4.52, 1.52)), 1.0 + options.occupancy_cost_weight * p,
              1e-5);
}

TEST(CostMap, UnknownCellsAreTraversableOnlyWhenAllowed) {
  // A free area at a known centre; its surroundings never observed.
  grid::OccupancyGrid grid{grid::GridOptions{}};
  for (int y = 0; y < 20; ++y) {
    for (int x = 0; x < 20; ++x) grid.AddLogOdds({x, y}, -2.0f);
  }
  CostMapOptions options;
  const Eigen::Vector2d outside(-0.5, 0.5);
  EXPECT_FALSE(CostMap(grid, options).Traversable(outside));
  options.unknown_is_traversable = true;
  const CostMap costmap(grid, options);
  EXPECT_TRUE(costmap.Traversable(outside));
  EXPECT_NEAR(costmap.Cost(outside), 1.0 + 0.5 * options.occupancy_cost_weight, 1e-6);
  // Unknown space is not an obstacle: the free area is not inflated.
  EXPECT_TRUE(std::isinf(costmap.Clearance(costmap.WorldToCell({0.5, 0.5}))));
  // ... unless asked: then the 1 m x 1 m free square keeps a robot radius
  // from its unknown surroundings, and only its centre stays enterable.
  CostMapOptions cautious;
  cautious.inflate_unknown = true;
  cautious.robot_radius_m = 0.25;
  const CostMap inflated(grid, cautious);
  EXPECT_TRUE(inflated.Traversable(Eigen::Vector2d(0.5, 0.5)));
  EXPECT_FALSE(inflated.Traversable(Eigen::Vector2d(0.1, 0.5)));
  EXPECT_FALSE(inflated.Traversable(Eigen::Vector2d(0.5, 0.9)));
  EXPECT_LT(inflated.Clearance(inflated.WorldToCell({0.5, 0.5})), 0.5);
}

TEST(CostMap, SegmentCostIsTheLineIntegralAndWallsBlockTheView) {
  const grid::OccupancyGrid grid = ToGrid(Room(6.0, 4.0, {{3.0, 0.0, 3.05, 2.5}}));
  CostMapOptions options;
  options.inflation_cost_weight = 0.0;
  const CostMap costmap(grid, options);
  const double c = costmap.min_cost();
  const Eigen::Vector2d a(0.8, 0.8), b(2.2, 3.1);
  EXPECT_NEAR(costmap.SegmentCost(a, b), (b - a).norm() * c, 1e-9);
  EXPECT_TRUE(costmap.LineOfSight(a, b));
  EXPECT_EQ(costmap.SegmentCost(a, a), 0.0);
  // Through the wall, or through its inflated zone, there is no view.
  EXPECT_FALSE(costmap.LineOfSight({1.0, 1.0}, {5.0, 1.0}));
  EXPECT_FALSE(costmap.LineOfSight({1.0, 2.6}, {5.0, 2.6}));
  EXPECT_TRUE(costmap.LineOfSight({1.0, 3.0}, {5.0, 3.0}));
  EXPECT_TRUE(std::isinf(costmap.SegmentCost({1.0, 1.0}, {5.0, 1.0})));
  // The nearest traversable cell to a point inside the wall's inflation.
  const std::optional<CellIndex> near = costmap.NearestTraversable({2.9, 1.02}, 0.5);
  ASSERT_TRUE(near.has_value());
  EXPECT_NEAR(costmap.CellCenter(*near).y(), 1.05, 1e-9);
  EXPECT_LT(costmap.CellCenter(*near).x(), 2.75);
  EXPECT_GE(test::DistanceToOccupied(grid, costmap.CellCenter(*near), 1.0), 0.25);
  EXPECT_FALSE(costmap.NearestTraversable({3.02, 1.0}, 0.1).has_value());
}

}  // namespace
}  // namespace sightline::planning
