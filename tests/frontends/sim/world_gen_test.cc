#include "frontends/sim/world_gen.h"

#include <gtest/gtest.h>

#include <utility>
#include <vector>

#include "tests/support/test_support.h"

namespace sightline::sim {
namespace {

using Kind = GeneratedWorldOptions::Kind;

// Labels the connected components of the cells for which 'member' is true
// (4-neighbourhood, or 8 with 'diagonal') and returns, per component, whether
// it touches the border of the map.
template <typename Member>
std::vector<bool> Components(const OccupancyMap& map, Member member, bool diagonal) {
  const GridGeometry& g = map.geometry();
  std::vector<int> label(map.cells().size(), -1);
  std::vector<bool> touches_border;
  std::vector<CellIndex> stack;
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      if (!member(CellIndex{x, y}) || label[g.Index({x, y})] >= 0) continue;
      const int id = static_cast<int>(touches_border.size());
      touches_border.push_back(false);
      stack.push_back({x, y});
      label[g.Index({x, y})] = id;
      while (!stack.empty()) {
        const CellIndex c = stack.back();
        stack.pop_back();
        if (c.x == 0 || c.y == 0 || c.x == g.width - 1 || c.y == g.height - 1) {
          touches_border[id] = true;
        }
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            if ((dx == 0 && dy == 0) || (!diagonal && dx != 0 && dy != 0)) continue;
            const CellIndex n{c.x + dx, c.y + dy};
            if (!g.Contains(n) || !member(n) || label[g.Index(n)] >= 0) continue;
            label[g.Index(n)] = id;
            stack.push_back(n);
          }
        }
      }
    }
  }
  return touches_border;
}

struct Topology {
  int free_components = 0;
  int holes = 0;  // components of non-free space enclosed by free space
};

// Free space with the 4-neighbourhood, its complement with the 8-neighbourhood
// (the dual pair for which digital topology's Jordan theorem holds): the
// number of complement components that do not reach the border is the number
// of holes in free space, i.e. of independent loops a robot can drive.
Topology FreeSpaceTopology(const OccupancyMap& map) {
  Topology t;
  const auto free = [&](const CellIndex& c) { return map.IsFree(c); };
  const auto not_free = [&](const CellIndex& c) { return !map.IsFree(c); };
  t.free_components = static_cast<int>(Components(map, free, false).size());
  for (bool border : Components(map, not_free, true)) t.holes += border ? 0 : 1;
  return t;
}

TEST(WorldGenTest, CorridorHasNoLoop) {
  const World world = GenerateWorld({});
  const Topology t = FreeSpaceTopology(world.map);
  EXPECT_EQ(t.free_components, 1) << "rooms must be reachable through their doors";
  EXPECT_EQ(t.holes, 0) << "the corridor world must be simply connected";
  EXPECT_EQ(world.name, "corridor");
}

TEST(WorldGenTest, LoopHasExactlyOneHole) {
  GeneratedWorldOptions options;
  options.kind = Kind::kLoop;
  const World world = GenerateWorld(options);
  const Topology t = FreeSpaceTopology(world.map);
  EXPECT_EQ(t.free_components, 1);
  EXPECT_EQ(t.holes, 1);
  EXPECT_EQ(world.name, "loop");
}

// Free runs along the line y = 'y' between the side corridors (x 2.5..37.5).
std::vector<std::pair<double, double>> FreeRunsAlongX(const OccupancyMap& map, double y) {
  std::vector<std::pair<double, double>> runs;
  bool in = false;
  for (double x = 2.5; x <= 37.5; x += 0.01) {
    const bool f = map.IsFreeAt({x, y});
    if (f && !in) runs.push_back({x, x});
    if (f) runs.back().second = x;
    in = f;
  }
  return runs;
}

TEST(WorldGenTest, LoopSidesHaveDoorRecessesAlternatelyInTheOuterAndInnerWall) {
  GeneratedWorldOptions options;
  options.kind = Kind::kLoop;
  const World world = GenerateWorld(options);
  // The bottom side (y 0..2): six recesses between the block's corners
  // (x 4..36, 6.4 m apart), 1 m wide and 0.4 m deep, the first, third and
  // fifth in the outer wall (y < 0), the others in the block's wall (y > 2).
  const auto outer = FreeRunsAlongX(world.map, -0.3);
  const auto inner = FreeRunsAlongX(world.map, 2.3);
  ASSERT_EQ(outer.size(), 3u);
  ASSERT_EQ(inner.size(), 3u);
  const double centres[6] = {4.0, 10.4, 16.8, 23.2, 29.6, 36.0};
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(0.5 * (outer[i].first + outer[i].second), centres[2 * i], 0.03);
    EXPECT_NEAR(outer[i].second - outer[i].first, 1.0, 0.06);
    EXPECT_NEAR(0.5 * (inner[i].first + inner[i].second), centres[2 * i + 1], 0.03);
  }
  EXPECT_TRUE(FreeRunsAlongX(world.map, -0.45).empty()) << "0.4 m deep";
  // Plain walls on request.
  options.loop_recess_spacing_m = 0.0;
  const World plain = GenerateWorld(options);
  EXPECT_TRUE(FreeRunsAlongX(plain.map, -0.3).empty());
  EXPECT_TRUE(FreeRunsAlongX(plain.map, 2.3).empty());
  options.loop_recess_spacing_m = -1.0;
  EXPECT_TRUE(
      testing::ThrowsInputError([&] { GenerateWorld(options); }, {"loop_recess_spacing_m"}));
}

TEST(WorldGenTest, CellValuesAndResolution) {
  for (const Kind kind : {Kind::kCorridor, Kind::kLoop}) {
    GeneratedWorldOptions options;
    options.kind = kind;
    options.resolution_m = 0.1;
    const World world = GenerateWorld(options);
    EXPECT_DOUBLE_EQ(world.map.resolution_m(), 0.1);
    int free = 0, wall = 0, unknown = 0;
    for (int8_t v : world.map.cells()) {
      ASSERT_TRUE(v == 0 || v == 100 || v == -1) << int(v);
      free += v == 0;
      wall += v == 100;
      unknown += v == -1;
    }
    EXPECT_GT(free, 0);
    EXPECT_GT(wall, 0);
    EXPECT_GT(unknown, 0);
    // The outside is unknown: the border of the map is never wall or free.
    const GridGeometry& g = world.map.geometry();
    for (int x = 0; x < g.width; ++x) {
      EXPECT_EQ(world.map.at({x, 0}), -1);
      EXPECT_EQ(world.map.at({x, g.height - 1}), -1);
    }
    // Free area: the corridor (and rooms) at least.
    EXPECT_GE(free * 0.01, options.length_m * options.corridor_width_m * 0.95);
  }
}

TEST(WorldGenTest, CorridorWidthMatchesOptions) {
  GeneratedWorldOptions options;
  options.corridor_width_m = 2.4;
  const World world = GenerateWorld(options);
  // Walk across the corridor at x = 2 m (no doors there): free from 0 to W.
  int free = 0;
  for (double y = -1.0; y < 4.0; y += 0.01) {
    if (world.map.IsFreeAt({2.0, y})) ++free;
  }
  EXPECT_NEAR(free * 0.01, 2.4, 0.06);
  EXPECT_EQ(world.map.ValueAt({2.0, -0.1}), 100);
  EXPECT_EQ(world.map.ValueAt({2.0, 2.5}), 100);
}

TEST(WorldGenTest, CamerasHangOnWallsAndLookDownTheCorridor) {
  for (const Kind kind : {Kind::kCorridor, Kind::kLoop}) {
    GeneratedWorldOptions options;
    options.kind = kind;
    const World world = GenerateWorld(options);
    const double perimeter =
        kind == Kind::kLoop ? 2.0 * (options.length_m + options.loop_height_m) : options.length_m;
    EXPECT_GE(world.cameras.size(), static_cast<size_t>(perimeter / options.camera_spacing_m) - 1);
    for (const CameraSpec& c : world.cameras) {
      SCOPED_TRACE(c.id);
      const Eigen::Vector3d p = c.pose_map_camera.translation();
      EXPECT_DOUBLE_EQ(p.z(), options.camera_height_m);
      EXPECT_TRUE(world.map.IsFreeAt(p.head<2>())) << "camera in the corridor, off the wall";
      // A wall within 0.3 m (it hangs on it).
      bool wall_near = false;
      for (double a = 0; a < 2 * M_PI; a += M_PI / 16) {
        wall_near |= world.map.CastRay(p.head<2>(), a, 1.0) < 0.3;
      }
      EXPECT_TRUE(wall_near);
      // It looks down the corridor: the point 3.5 m along its optical axis
      // projected to 1 m height is free and in sight.
      const Eigen::Vector3d z = c.pose_map_camera.linear().col(2);
      EXPECT_LT(z.z(), 0.0) << "looks down";
      const double t = (1.0 - p.z()) / z.z();
      const Eigen::Vector3d at = p + t * z;
      const double ahead = (at - p).head<2>().norm();
      EXPECT_GT(ahead, 1.5);
      EXPECT_LT(ahead, 4.0);
      EXPECT_TRUE(world.map.IsFreeAt(at.head<2>()));
      EXPECT_TRUE(world.map.LineOfSight(p.head<2>(), at.head<2>()));
      EXPECT_TRUE(c.intrinsics.IsValid());
      EXPECT_NEAR(c.intrinsics.HorizontalFov(), 70.0 * M_PI / 180.0, 1e-9);
      EXPECT_EQ(world.FindCamera(c.id), &c) << "ids are unique";
    }
  }
}

TEST(WorldGenTest, DefaultSensors) {
  const World world = GenerateWorld({});
  EXPECT_EQ(world.laser.beams, 361);
  EXPECT_NEAR(world.laser.fov_rad, M_PI, 1e-12);
  EXPECT_DOUBLE_EQ(world.laser.max_range_m, 8.0);
  ASSERT_EQ(world.target.tags.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    const TargetTag& tag = world.target.tags[i];
    EXPECT_EQ(tag.id, i);
    EXPECT_DOUBLE_EQ(tag.size_m, 0.2);
    EXPECT_NEAR(tag.pose_robot_tag.translation().z(), 0.6, 1e-12);
    // Faces front, left, back, right: the face normal (-z) points outward.
    const Eigen::Vector3d normal = -tag.pose_robot_tag.linear().col(2);
    const double facing = i * M_PI / 2;
    EXPECT_NEAR(normal.x(), std::cos(facing), 1e-12);
    EXPECT_NEAR(normal.y(), std::sin(facing), 1e-12);
    EXPECT_NEAR(normal.z(), 0.0, 1e-12);
    // Tag y (down in the image) points down in the world.
    EXPECT_NEAR(tag.pose_robot_tag.linear().col(1).z(), -1.0, 1e-12);
  }
  EXPECT_TRUE(world.odometry_noise.IsValid());
  EXPECT_TRUE(world.map.IsFreeAt(world.start_pose_map_robot.translation()));
}

TEST(WorldGenTest, RejectsInvalidOptions) {
  GeneratedWorldOptions options;
  options.resolution_m = 0.0;
  EXPECT_TRUE(testing::ThrowsInputError([&] { GenerateWorld(options); }, {"resolution_m"}));
  options = {};
  options.kind = Kind::kLoop;
  options.loop_height_m = 3.0;
  EXPECT_TRUE(testing::ThrowsInputError([&] { GenerateWorld(options); }, {"loop_height_m"}));
  std::string why;
  EXPECT_TRUE(GeneratedWorldOptions{}.IsValid(&why)) << why;
}

}  // namespace
}  // namespace sightline::sim
