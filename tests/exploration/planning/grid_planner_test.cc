#include "exploration/planning/grid_planner.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/exploration/planning/planning_fixtures.h"

namespace sightline::planning {
namespace {

using test::Box;
using test::Room;
using test::ToGrid;

// Checks every 1 cm of 'path' keeps 'radius_m' from every occupied cell.
::testing::AssertionResult KeepsClear(const grid::OccupancyGrid& grid, const GridPath& path,
                                      double radius_m, size_t first_segment = 0) {
  for (size_t i = first_segment; i + 1 < path.points.size(); ++i) {
    const Eigen::Vector2d a = path.points[i], b = path.points[i + 1];
    const int steps = std::max(1, static_cast<int>(std::ceil((b - a).norm() / 0.01)));
    for (int s = 0; s <= steps; ++s) {
      const Eigen::Vector2d p = a + (b - a) * (double(s) / steps);
      const double d = test::DistanceToOccupied(grid, p, radius_m + 0.1);
      if (d < radius_m - 1e-9) {
        return ::testing::AssertionFailure() << "point " << p.transpose() << " of segment " << i
                                             << " is " << d << " m from an occupied cell";
      }
    }
  }
  return ::testing::AssertionSuccess();
}

double PolylineLength(const std::vector<Eigen::Vector2d>& points) {
  double length = 0.0;
  for (size_t i = 1; i < points.size(); ++i) length += (points[i] - points[i - 1]).norm();
  return length;
}

// The hospital floor plan, its cost map (defaults) and goals near the demo
// path's waypoints (data/worlds/hospital/demo_path.txt), snapped to the
// nearest traversable cell.
struct Hospital {
  Hospital() : grid(ToGrid(test::HospitalMap())), costmap(grid, CostMapOptions{}) {
    for (const Eigen::Vector2d& w :
         {Eigen::Vector2d(-4.4, 4.5), Eigen::Vector2d(-5.0, -33.4), Eigen::Vector2d(10.5, -33.5),
          Eigen::Vector2d(5.5, -24.5), Eigen::Vector2d(5.0, 2.0), Eigen::Vector2d(-11.5, 18.2),
          Eigen::Vector2d(-5.1, 15.9)}) {
      const std::optional<CellIndex> c = costmap.NearestTraversable(w, 0.5);
      if (c) goals.push_back(costmap.CellCenter(*c));
    }
  }
  const Eigen::Vector2d start{0.0, 9.5};  // the world's start pose
  grid::OccupancyGrid grid;
  CostMap costmap;
  std::vector<Eigen::Vector2d> goals;
};
const Hospital& SharedHospital() {
  static const Hospital* hospital = new Hospital();
  return *hospital;
}

CostMapOptions NoInflationCost() {
  CostMapOptions options;
  options.inflation_cost_weight = 0.0;
  return options;
}

TEST(PlanPath, EmptyRoomLengthIsTheOctileDistance) {
  const grid::OccupancyGrid grid = ToGrid(Room(10.0, 6.0));
  const CostMap costmap(grid, {});
  // Cell centres 70 x 30 cells apart, all at least 1.5 m from the walls (no
  // inflation cost): every octile path is optimal, 40 + 30 sqrt(2) cells.
  const Eigen::Vector2d start(1.55, 1.55), goal(8.55, 4.55);
  PlanStatus status;
  const std::optional<GridPath> path = PlanPath(costmap, start, goal, {}, &status);
  ASSERT_TRUE(path.has_value()) << ToString(status);
  EXPECT_EQ(status, PlanStatus::kSuccess);
  const double octile = 0.1 * (40.0 + 30.0 * M_SQRT2);
  EXPECT_NEAR(path->length_m, octile, 1e-9);
  EXPECT_NEAR(path->cost, octile * costmap.min_cost(), 1e-9);
  EXPECT_NEAR(PolylineLength(path->points), path->length_m, 1e-12);
  EXPECT_EQ(path->points.front(), start);
  EXPECT_EQ(path->points.back(), goal);
  // Smoothed: the straight line.
  const GridPath smooth = SmoothPath(costmap, *path);
  EXPECT_EQ(smooth.points.size(), 2u);
  EXPECT_NEAR(smooth.length_m, (goal - start).norm(), 1e-9);
  EXPECT_NEAR(smooth.cost, (goal - start).norm() * costmap.min_cost(), 1e-9);
}

// Shortest path of a disc of radius r from S = (2, 2) to G = (8.05, 2)
// around the top of the wall [5, 5.05] x [0, 4]: tangent to the circle of
// radius r around the corner (5, 4), along its arc to the top, across the
// wall's 5 cm, and the mirror image down to G.
double DetourLength(double r) {
  const Eigen::Vector2d s(2.0, 2.0), corner(5.0, 4.0);
  const double d = (s - corner).norm();
  const double to_start = std::atan2(s.y() - corner.y(), s.x() - corner.x()) + 2.0 * M_PI;
  const double arc = to_start - std::acos(r / d) - M_PI / 2;  // tangent point to the top
  return 2.0 * (std::sqrt(d * d - r * r) + r * arc) + 0.05;
}

TEST(PlanPath, DetourAroundAWallHasTheTangentAndArcLength) {
  const grid::OccupancyGrid grid = ToGrid(Room(10.0, 8.0, {{5.0, 0.0, 5.05, 4.0}}));
  const CostMap costmap(grid, NoInflationCost());
  const Eigen::Vector2d start(2.0, 2.0), goal(8.05, 2.0);
  const std::optional<GridPath> path = PlanPath(costmap, start, goal);
  ASSERT_TRUE(path.has_value());
  const GridPath smooth = SmoothPath(costmap, *path);
  const double r = costmap.options().robot_radius_m;
  // Lower bound: the exact disc path. A planning cell is traversable only
  // when its whole square keeps the radius, so on the 0.1 m grid the free
  // cells nearest the wall's end are up to a cell further out (0.35 m above
  // its top), and the polygon turns where it sees past them: measured
  // 7.753 m against 7.572 m, 2.4% longer.
  const double res = costmap.resolution_m();
  EXPECT_GE(smooth.length_m, DetourLength(r) - 1e-9);
  EXPECT_LE(smooth.length_m, 1.03 * DetourLength(r));
  EXPECT_GT(smooth.length_m, (goal - start).norm() + 1.4);  // a real detour (7.57 vs 6.05 m)
  EXPECT_GE(path->length_m, smooth.length_m);
  EXPECT_LE(path->length_m, 1.09 * DetourLength(r + res));  // octile overhead <= 8.3%
  EXPECT_TRUE(KeepsClear(grid, *path, r));
  EXPECT_TRUE(KeepsClear(grid, smooth, r));
  std::cout << "detour: smoothed " << smooth.length_m << " m, raw " << path->length_m
            << " m, exact disc path " << DetourLength(r) << " m\n";
}

TEST(PlanPath, GapPassesAThinRobotAndBlocksAWideOne) {
  // A wall across the room with a 0.8 m gap at y in [2.6, 3.4].
  const grid::OccupancyGrid grid =
      ToGrid(Room(10.0, 6.0, {{5.0, 0.0, 5.05, 2.6}, {5.0, 3.4, 5.05, 6.0}}));
  const Eigen::Vector2d start(2.0, 1.0), goal(8.0, 1.0);
  CostMapOptions thin;
  thin.robot_radius_m = 0.25;
  const CostMap thin_map(grid, thin);
  const std::optional<GridPath> path = PlanPath(thin_map, start, goal);
  ASSERT_TRUE(path.has_value());
  EXPECT_TRUE(KeepsClear(grid, *path, 0.25));
  // It goes through the gap.
  bool crossed = false;
  for (const Eigen::Vector2d& p : path->points) {
    if (std::abs(p.x() - 5.025) < 0.1) {
      crossed = true;
      EXPECT_GT(p.y(), 2.6 + 0.25);
      EXPECT_LT(p.y(), 3.4 - 0.25);
    }
  }
  EXPECT_TRUE(crossed);
  CostMapOptions wide;
  wide.robot_radius_m = 0.45;
  const CostMap wide_map(grid, wide);
  PlanStatus status;
  EXPECT_FALSE(PlanPath(wide_map, start, goal, {}, &status).has_value());
  EXPECT_EQ(status, PlanStatus::kNoPath);
  EXPECT_FALSE(CostField(wide_map, start).Reachable(goal));
}

TEST(PlanPath, UnreachableAndBlockedGoalsReturnNullopt) {
  // A closed 2 m x 2 m box inside the room: free inside, but walled off.
  OccupancyMap map = Room(10.0, 8.0, {{6.0, 2.0, 8.0, 4.0}});
  test::Draw(&map, {6.1, 2.1, 7.9, 3.9}, 0);
  const grid::OccupancyGrid grid = ToGrid(map);
  const CostMap costmap(grid, {});
  const Eigen::Vector2d start(2.0, 2.0), inside(7.0, 3.0), in_wall(6.02, 3.0);
  ASSERT_TRUE(costmap.Traversable(inside));
  PlanStatus status;
  EXPECT_FALSE(PlanPath(costmap, start, inside, {}, &status).has_value());
  EXPECT_EQ(status, PlanStatus::kNoPath);
  EXPECT_FALSE(PlanPath(costmap, start, in_wall, {}, &status).has_value());
  EXPECT_EQ(status, PlanStatus::kGoalBlocked);
  EXPECT_FALSE(PlanPath(costmap, start, {50.0, 50.0}, {}, &status).has_value());
  EXPECT_EQ(status, PlanStatus::kGoalBlocked);
  const CostField field(costmap, start);
  EXPECT_FALSE(field.Reachable(inside));
  EXPECT_TRUE(std::isinf(field.CostTo(inside)));
  EXPECT_TRUE(std::isinf(field.LengthTo(in_wall)));
  EXPECT_FALSE(field.PathTo({50.0, 50.0}).has_value());
  EXPECT_TRUE(field.Reachable({4.0, 6.0}));
}

TEST(PlanPath, StartInTheInflatedZoneSearchesFromTheNearestTraversableCell) {
  const grid::OccupancyGrid grid = ToGrid(Room(6.0, 4.0));
  const CostMap costmap(grid, {});
  const Eigen::Vector2d start(0.2, 2.0), goal(4.0, 2.0);  // 0.15 m from the left wall
  ASSERT_FALSE(costmap.Traversable(start));
  const std::optional<GridPath> path = PlanPath(costmap, start, goal);
  ASSERT_TRUE(path.has_value());
  EXPECT_EQ(path->points.front(), start);
  ASSERT_GE(path->points.size(), 3u);
  EXPECT_TRUE(costmap.Traversable(path->points[1]));
  EXPECT_LE((path->points[1] - start).norm(), 0.5);
  EXPECT_TRUE(KeepsClear(grid, *path, 0.25, 1));  // after leaving the inflated zone
  PlannerOptions strict;
  strict.start_search_radius_m = 0.0;
  PlanStatus status;
  EXPECT_FALSE(PlanPath(costmap, start, goal, strict, &status).has_value());
  EXPECT_EQ(status, PlanStatus::kStartBlocked);
  // The cost field agrees.
  const CostField field(costmap, start);
  EXPECT_TRUE(field.start_valid());
  EXPECT_NEAR(field.CostTo(goal), path->cost, 1e-9);
  CostFieldOptions strict_field;
  strict_field.start_search_radius_m = 0.0;
  EXPECT_FALSE(CostField(costmap, start, strict_field).Reachable(goal));
}

TEST(PlanPath, BadInputThrowsInputError) {
  const grid::OccupancyGrid grid = ToGrid(Room(4.0, 4.0));
  const CostMap costmap(grid, {});
  EXPECT_TRUE(testing::ThrowsInputError(
      [&] {
        PlanPath(costmap, {NAN, 1.0}, {2.0, 2.0});
      },
      {"start is not finite"}));
  PlannerOptions bad;
  bad.start_search_radius_m = -1.0;
  EXPECT_TRUE(testing::ThrowsInputError(
      [&] {
        PlanPath(costmap, {1.0, 1.0}, {2.0, 2.0}, bad);
      },
      {"start_search_radius_m"}));
  CostFieldOptions bad_field;
  bad_field.max_cost = NAN;
  EXPECT_TRUE(testing::ThrowsInputError(
      [&] {
        CostField(costmap, {1.0, 1.0}, bad_field);
      },
      {"max_cost"}));
}

TEST(PlanPath, HospitalPathsKeepTheRobotRadiusFromEveryOccupiedCell) {
  const Hospital& h = SharedHospital();
  ASSERT_GE(h.goals.size(), 6u);
  for (const Eigen::Vector2d& goal : h.goals) {
    const std::optional<GridPath> path = PlanPath(h.costmap, h.start, goal);
    ASSERT_TRUE(path.has_value()) << goal.transpose();
    const GridPath smooth = SmoothPath(h.costmap, *path);
    EXPECT_TRUE(KeepsClear(h.grid, *path, 0.25)) << goal.transpose();
    EXPECT_TRUE(KeepsClear(h.grid, smooth, 0.25)) << goal.transpose();
    // String pulling keeps the ends, shortens and never costs more.
    EXPECT_EQ(smooth.points.front(), path->points.front());
    EXPECT_EQ(smooth.points.back(), path->points.back());
    EXPECT_LT(smooth.points.size(), path->points.size() / 4);
    EXPECT_LE(smooth.length_m, path->length_m + 1e-9);
    EXPECT_LE(smooth.cost, path->cost * (1.0 + 1e-9));
    EXPECT_NEAR(PolylineLength(smooth.points), smooth.length_m, 1e-9);
    for (size_t i = 0; i + 1 < smooth.points.size(); ++i) {
      EXPECT_TRUE(h.costmap.LineOfSight(smooth.points[i], smooth.points[i + 1]));
    }
  }
}

TEST(CostField, AgreesWithPlanPathAtSeveralGoals) {
  const Hospital& h = SharedHospital();
  const CostField field(h.costmap, h.start);
  ASSERT_TRUE(field.start_valid());
  EXPECT_GT(field.cells_reached(), 50000);
  for (const Eigen::Vector2d& goal : h.goals) {
    const std::optional<GridPath> path = PlanPath(h.costmap, h.start, goal);
    ASSERT_TRUE(path.has_value());
    ASSERT_TRUE(field.Reachable(goal));
    EXPECT_NEAR(field.CostTo(goal), path->cost, 1e-9 * path->cost) << goal.transpose();
    const std::optional<GridPath> from_field = field.PathTo(goal);
    ASSERT_TRUE(from_field.has_value());
    EXPECT_NEAR(from_field->cost, path->cost, 1e-9 * path->cost);
    EXPECT_NEAR(field.LengthTo(goal), from_field->length_m, 1e-12);
    EXPECT_NEAR(PolylineLength(from_field->points), from_field->length_m, 1e-9);
    EXPECT_EQ(from_field->points.front(), h.start);
    EXPECT_EQ(from_field->points.back(), goal);
    // Equal-cost paths may differ in their cells, never in their length by
    // more than the rounding of the tie.
    EXPECT_NEAR(from_field->length_m, path->length_m, 0.05 * path->length_m);
  }
}

TEST(CostField, MaxCostBoundsTheSearch) {
  const grid::OccupancyGrid grid = ToGrid(Room(10.0, 4.0));
  const CostMap costmap(grid, {});
  const Eigen::Vector2d start(1.0, 2.0), near(3.0, 2.0), far(8.0, 2.0);
  const CostField full(costmap, start);
  CostFieldOptions bounded;
  bounded.max_cost = 0.5 * (full.CostTo(near) + full.CostTo(far));
  const CostField field(costmap, start, bounded);
  EXPECT_TRUE(field.Reachable(near));
  EXPECT_FALSE(field.Reachable(far));
  EXPECT_DOUBLE_EQ(field.CostTo(near), full.CostTo(near));
  EXPECT_LT(field.cells_reached(), full.cells_reached());
}

TEST(PlanPath, TheSimulatorDrivesTheSmoothedPathThroughTheHospital) {
  // Map the hospital on the demo drive (true poses), then plan from the
  // start through the map to far goals and drive each smoothed path in the
  // simulator, which rejects any segment whose swept disc touches a cell
  // that is not free in the true map.
  const World world = test::LoadWorld("hospital");
  const grid::OccupancyGrid grid = test::GridFromDemoDrive(world, "hospital");
  const CostMap costmap(grid, {});
  const Eigen::Vector2d start = world.start_pose_map_robot.translation();
  const CostField field(costmap, start);
  int driven = 0;
  for (const Eigen::Vector2d& target :
       {Eigen::Vector2d(-5.0, -33.4), Eigen::Vector2d(5.5, -24.5), Eigen::Vector2d(-11.5, 18.2)}) {
    const std::optional<CellIndex> goal_cell = costmap.NearestTraversable(target, 0.5);
    ASSERT_TRUE(goal_cell.has_value()) << target.transpose();
    const Eigen::Vector2d goal = costmap.CellCenter(*goal_cell);
    ASSERT_TRUE(field.Reachable(goal)) << goal.transpose();
    const GridPath path = SmoothPath(costmap, *field.PathTo(goal));
    std::vector<Waypoint> waypoints;
    for (size_t i = 1; i < path.points.size(); ++i) waypoints.push_back({path.points[i], {}});
    sim::SimulatorOptions options;
    options.simulate_laser = false;
    options.simulate_cameras = false;
    sim::Simulator sim(world, options, 3);
    EXPECT_NO_THROW(sim.DrivePath(waypoints)) << "to " << goal.transpose();
    EXPECT_NEAR(sim.distance_travelled_m(), path.length_m, 0.01);
    ++driven;
  }
  EXPECT_EQ(driven, 3);
}

TEST(ToPlannedPath, SpacesPosesAlongTheDirectionOfTravel) {
  GridPath path;
  path.points = {{0.0, 0.0}, {1.0, 0.0}, {1.0, 0.0}, {1.0, 2.0}};
  path.length_m = 3.0;
  const PlannedPath planned = ToPlannedPath(path, 0.3, 2.0);
  const std::vector<Pose2>& poses = planned.poses_map_robot;
  // 4 steps of 0.25 m, then 7 of 2/7 m; the duplicate point is skipped.
  ASSERT_EQ(poses.size(), 1u + 4u + 7u);
  EXPECT_TRUE(testing::Pose2Near(Pose2(0.0, 0.0, 2.0), poses.front(), 1e-12, 1e-12));
  EXPECT_TRUE(testing::Pose2Near(Pose2(1.0, 0.0, 0.0), poses[4], 1e-12, 1e-12));
  EXPECT_TRUE(testing::Pose2Near(Pose2(1.0, 2.0, M_PI / 2), poses.back(), 1e-12, 1e-12));
  for (size_t i = 1; i < poses.size(); ++i) {
    EXPECT_LE((poses[i].translation() - poses[i - 1].translation()).norm(), 0.3 + 1e-12);
    EXPECT_NEAR(poses[i].yaw, i <= 4 ? 0.0 : M_PI / 2, 1e-12);
  }
  EXPECT_NEAR(planned.LengthM(), 3.0, 1e-12);
  EXPECT_TRUE(testing::ThrowsInputError([&] { ToPlannedPath(path, 0.0, 0.0); }, {"spacing_m"}));
  EXPECT_TRUE(ToPlannedPath(GridPath{}, 0.1, 0.0).poses_map_robot.empty());
}

}  // namespace
}  // namespace sightline::planning
