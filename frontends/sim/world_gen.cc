// Generated buildings. Free space is a union of axis-aligned rectangles
// (corridor, rooms, doors); every other cell within the wall thickness of
// free space is wall (occupied), the rest unknown, as in a map a laser would
// build of the building. The corridor world is a tree (rooms hang off the
// corridor by one door each), the situation of Stachniss et al. 2005's
// building-79 experiment (Sec. VI-D, Fig. 6) where no loop can be closed; the
// loop world is a single ring corridor (their Fig. 1/7), where closing the
// loop is what reduces the uncertainty.
#include "frontends/sim/world_gen.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "estimation/geometry/error.h"
#include "estimation/geometry/pose3.h"

namespace sightline::sim {

namespace {

constexpr int8_t kFree = 0;
constexpr int8_t kWall = 100;
// Unknown space kept around the outer walls, m.
constexpr double kOuterMarginM = 1.0;
// Cameras hang this far off the wall face (a bracket), m.
constexpr double kCameraOffWallM = 0.05;
// Cameras look down the corridor at a point this far ahead, at this height:
// the target (tags at 0.6 m) is then near the image centre at 3-4 m, where a
// 0.2 m tag spans ~25 px in a 640 px, 70 deg camera.
constexpr double kLookAheadM = 3.5;
constexpr double kLookAtHeightM = 1.0;
// Side rooms of the corridor world.
constexpr double kRoomSpacingM = 10.0;
constexpr double kRoomWidthM = 4.0;
constexpr double kRoomDepthM = 3.0;
constexpr double kDoorWidthM = 1.0;
// Door recesses of the loop world.
constexpr double kRecessWidthM = 1.0;
constexpr double kRecessDepthM = 0.4;
// Recesses keep this far from the inner block's corners, m.
constexpr double kRecessCornerClearanceM = 2.0;

struct Rect {
  double x0, y0, x1, y1;
};

// A camera on a wall: the point of the wall face it hangs on, the normal
// from the wall into the corridor, and the corridor direction it looks along
// with the free length available ahead of it.
struct WallMount {
  Eigen::Vector2d face_m;
  Eigen::Vector2d into_corridor;
  Eigen::Vector2d look_direction;
  double free_ahead_m;
  double corridor_half_width_m;
};

OccupancyMap Rasterize(const std::vector<Rect>& free_rects, double resolution_m,
                       double wall_thickness_m) {
  double min_x = free_rects[0].x0, min_y = free_rects[0].y0;
  double max_x = free_rects[0].x1, max_y = free_rects[0].y1;
  for (const Rect& r : free_rects) {
    min_x = std::min(min_x, r.x0);
    min_y = std::min(min_y, r.y0);
    max_x = std::max(max_x, r.x1);
    max_y = std::max(max_y, r.y1);
  }
  const double pad = wall_thickness_m + kOuterMarginM;
  GridGeometry g;
  g.resolution_m = resolution_m;
  // The origin on a multiple of the resolution, so that rectangle edges at
  // round coordinates fall on cell boundaries.
  // (rounded to 1e-9 m so that map files show -1.2, not -1.2000000000000002).
  auto snap = [&](double v) {
    return std::round(std::floor(v / resolution_m) * resolution_m * 1e9) / 1e9;
  };
  g.origin_m = Eigen::Vector2d(snap(min_x - pad), snap(min_y - pad));
  g.width = static_cast<int>(std::ceil((max_x + pad - g.origin_m.x()) / resolution_m));
  g.height = static_cast<int>(std::ceil((max_y + pad - g.origin_m.y()) / resolution_m));
  OccupancyMap map(g, OccupancyMap::kUnknown);

  std::vector<uint8_t> free(map.cells().size(), 0);
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      const Eigen::Vector2d c = g.CellCenter({x, y});
      for (const Rect& r : free_rects) {
        if (c.x() > r.x0 && c.x() < r.x1 && c.y() > r.y0 && c.y() < r.y1) {
          free[g.Index({x, y})] = 1;
          break;
        }
      }
    }
  }
  // Walls: every non-free cell within the wall thickness (Chebyshev distance,
  // so that corners stay square) of a free cell.
  const int k = std::max(1, static_cast<int>(std::lround(wall_thickness_m / resolution_m)));
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      if (!free[g.Index({x, y})]) continue;
      map.set({x, y}, kFree);
      for (int dy = -k; dy <= k; ++dy) {
        for (int dx = -k; dx <= k; ++dx) {
          const CellIndex n{x + dx, y + dy};
          if (g.Contains(n) && !free[g.Index(n)]) map.set(n, kWall);
        }
      }
    }
  }
  return map;
}

// Fills the camera in front of 'mount', moved along the wall (up to 3 m
// either way) when the wall behind it is a door opening.
CameraSpec MountCamera(const OccupancyMap& map, const WallMount& mount, double wall_thickness_m,
                       double height_m, int number) {
  Eigen::Vector2d face = mount.face_m;
  double ahead = mount.free_ahead_m;
  for (int i = 1; i <= 24; ++i) {
    const Eigen::Vector2d behind = face - 0.5 * wall_thickness_m * mount.into_corridor;
    if (map.IsOccupied(map.geometry().WorldToCell(behind))) break;
    const double shift = 0.25 * ((i + 1) / 2) * (i % 2 == 1 ? -1.0 : 1.0);
    face = mount.face_m + shift * mount.look_direction;
    ahead = mount.free_ahead_m - shift;
  }
  const Eigen::Vector2d position = face + kCameraOffWallM * mount.into_corridor;
  // The centre line of the corridor, kLookAheadM ahead (less near its end).
  const double look_ahead = std::clamp(ahead - 0.5, 0.5, kLookAheadM);
  const Eigen::Vector2d look_at =
      face + mount.corridor_half_width_m * mount.into_corridor + look_ahead * mount.look_direction;

  CameraSpec camera;
  char id[16];
  std::snprintf(id, sizeof(id), "cam%02d", number);
  camera.id = id;
  CameraIntrinsics& k = camera.intrinsics;
  k.width = 640;
  k.height = 480;
  // 70 deg horizontal field of view, principal point at the image centre,
  // mild barrel distortion as in typical wide-angle surveillance cameras.
  k.fx = k.fy = 0.5 * k.width / std::tan(0.5 * 70.0 * M_PI / 180.0);
  k.cx = 0.5 * (k.width - 1);
  k.cy = 0.5 * (k.height - 1);
  k.distortion = {-0.08, 0.01, 0.0, 0.0, 0.0};
  camera.max_detection_range_m = 8.0;
  camera.pose_map_camera = LookAt(Eigen::Vector3d(position.x(), position.y(), height_m),
                                  Eigen::Vector3d(look_at.x(), look_at.y(), kLookAtHeightM));
  return camera;
}

// A straight corridor along +x from (0, 0) to (L, W) with side rooms,
// alternately above and below, each joined to the corridor by one door.
std::vector<Rect> CorridorRects(const GeneratedWorldOptions& o) {
  const double w = o.corridor_width_m, t = o.wall_thickness_m, l = o.length_m;
  std::vector<Rect> rects = {{0.0, 0.0, l, w}};
  const int rooms = std::max(1, static_cast<int>(l / kRoomSpacingM));
  const double room_width = std::min(kRoomWidthM, l / rooms - 2.0 * t);
  const double door = std::min(kDoorWidthM, 0.5 * room_width);
  for (int i = 0; i < rooms; ++i) {
    const double cx = l * (i + 0.5) / rooms;
    const bool above = i % 2 == 0;
    const double y0 = above ? w + t : -t - kRoomDepthM;
    rects.push_back({cx - 0.5 * room_width, y0, cx + 0.5 * room_width, y0 + kRoomDepthM});
    rects.push_back({cx - 0.5 * door, above ? w - 0.01 : -t - 0.01, cx + 0.5 * door,
                     above ? w + t + 0.01 : 0.01});
  }
  return rects;
}

std::vector<WallMount> CorridorMounts(const GeneratedWorldOptions& o) {
  const double w = o.corridor_width_m, l = o.length_m;
  const int n = std::max(1, static_cast<int>(l / o.camera_spacing_m));
  std::vector<WallMount> mounts;
  for (int i = 0; i < n; ++i) {
    const double x = l * (i + 0.5) / n;
    // Alternate walls and viewing directions, so that the robot is seen
    // from the front and from behind as it drives either way.
    if (i % 2 == 0) {
      mounts.push_back({{x, 0.0}, {0.0, 1.0}, {1.0, 0.0}, l - x, 0.5 * w});
    } else {
      mounts.push_back({{x, w}, {0.0, -1.0}, {-1.0, 0.0}, x, 0.5 * w});
    }
  }
  return mounts;
}

// A ring corridor: the rectangle (0, 0)-(L, H) minus its interior block,
// with door recesses (GeneratedWorldOptions::loop_recess_spacing_m).
std::vector<Rect> LoopRects(const GeneratedWorldOptions& o) {
  const double w = o.corridor_width_m, l = o.length_m, h = o.loop_height_m;
  std::vector<Rect> rects = {
      {0.0, 0.0, l, w}, {0.0, h - w, l, h}, {0.0, 0.0, w, h}, {l - w, 0.0, l, h}};
  if (o.loop_recess_spacing_m <= 0.0) return rects;
  // Each side: the corridor's span along its axis, and its outer and inner
  // wall faces across it (a recess goes kRecessDepthM beyond the face; the
  // extra 0.01 m joins it to the corridor's cells).
  struct Side {
    bool along_x;
    double from, to;      // along the axis: the inner block's corners
    double outer, inner;  // wall face coordinates across the axis
  };
  const double d = kRecessDepthM + 0.01;
  const Side sides[4] = {{true, w, l - w, 0.0, w},
                         {false, w, h - w, l, l - w},
                         {true, w, l - w, h, h - w},
                         {false, w, h - w, 0.0, w}};
  int count = 0;
  for (const Side& side : sides) {
    const double span = side.to - side.from - 2.0 * kRecessCornerClearanceM;
    if (span < kRecessWidthM) continue;
    const int n = std::max(1, static_cast<int>(std::floor(span / o.loop_recess_spacing_m)) + 1);
    for (int i = 0; i < n; ++i) {
      const double c =
          side.from + kRecessCornerClearanceM + (n == 1 ? 0.5 * span : span * i / (n - 1.0));
      const bool outer = count++ % 2 == 0;
      const double face = outer ? side.outer : side.inner;
      // Outward from the corridor: away from the other wall.
      const double sign = (outer ? side.outer - side.inner : side.inner - side.outer) > 0 ? 1 : -1;
      const double a0 = c - 0.5 * kRecessWidthM, a1 = c + 0.5 * kRecessWidthM;
      const double b0 = std::min(face - sign * 0.01, face + sign * d);
      const double b1 = std::max(face - sign * 0.01, face + sign * d);
      rects.push_back(side.along_x ? Rect{a0, b0, a1, b1} : Rect{b0, a0, b1, a1});
    }
  }
  return rects;
}

std::vector<WallMount> LoopMounts(const GeneratedWorldOptions& o) {
  const double w = o.corridor_width_m, l = o.length_m, h = o.loop_height_m;
  const double hw = 0.5 * w;
  // The centre line, counter-clockwise: start corner, direction, length.
  struct Side {
    Eigen::Vector2d start, direction;
    double length;
  };
  const Side sides[4] = {{{hw, hw}, {1, 0}, l - w},
                         {{l - hw, hw}, {0, 1}, h - w},
                         {{l - hw, h - hw}, {-1, 0}, l - w},
                         {{hw, h - hw}, {0, -1}, h - w}};
  std::vector<WallMount> mounts;
  for (const Side& side : sides) {
    const int n = std::max(1, static_cast<int>(std::lround(side.length / o.camera_spacing_m)));
    // Left of the travel direction is the inner block (counter-clockwise).
    const Eigen::Vector2d left(-side.direction.y(), side.direction.x());
    for (int i = 0; i < n; ++i) {
      const double s = side.length * (i + 0.5) / n;
      const Eigen::Vector2d centre = side.start + s * side.direction;
      const bool outer = mounts.size() % 2 == 0;
      const Eigen::Vector2d into = outer ? left : Eigen::Vector2d(-left);
      // Past the corner the corridor goes on for half its width.
      mounts.push_back({centre - hw * into, into, side.direction, side.length - s + hw, hw});
    }
  }
  return mounts;
}

// The robot's target: four 0.2 m tags on the faces of a mast at the robot's
// centre, 0.6 m up, facing front, left, back and right, so that a camera sees
// at least one whatever the robot's heading.
TargetModel MastTarget() {
  TargetModel target;
  target.family = "tag36h11";
  constexpr double kMastHalfWidthM = 0.12;
  constexpr double kTagHeightM = 0.6;
  for (int i = 0; i < 4; ++i) {
    const double facing = i * 0.5 * M_PI;
    const Eigen::Vector3d out(std::cos(facing), std::sin(facing), 0.0);
    const Eigen::Vector3d centre = kMastHalfWidthM * out + Eigen::Vector3d(0, 0, kTagHeightM);
    TargetTag tag;
    tag.id = i;
    tag.size_m = 0.2;
    // A vertical tag is oriented like a camera looking into its face.
    tag.pose_robot_tag = LookAt(centre, centre - out);
    target.tags.push_back(tag);
  }
  return target;
}

}  // namespace

bool GeneratedWorldOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& s) {
    if (why != nullptr) *why = s;
    return false;
  };
  const std::initializer_list<std::pair<double, const char*>> sizes = {
      {resolution_m, "resolution_m"},
      {corridor_width_m, "corridor_width_m"},
      {length_m, "length_m"},
      {loop_height_m, "loop_height_m"},
      {wall_thickness_m, "wall_thickness_m"},
      {camera_spacing_m, "camera_spacing_m"},
      {camera_height_m, "camera_height_m"}};
  if (!std::isfinite(loop_recess_spacing_m) ||
      !(loop_recess_spacing_m == 0.0 || loop_recess_spacing_m >= 2.0 * kRecessWidthM)) {
    return fail("loop_recess_spacing_m must be 0 (no recesses) or >= 2 recess widths (2 m)");
  }
  for (const auto& [value, name] : sizes) {
    if (!(value > 0.0) || !std::isfinite(value)) {
      return fail(std::string(name) + " must be > 0 and finite");
    }
  }
  if (wall_thickness_m < resolution_m) return fail("wall_thickness_m must be >= resolution_m");
  if (corridor_width_m < 4.0 * resolution_m) return fail("corridor_width_m is under 4 cells");
  if (length_m < 2.0 * corridor_width_m) return fail("length_m must be >= 2 corridor widths");
  if (kind == Kind::kLoop && loop_height_m < 2.0 * corridor_width_m + 2.0 * wall_thickness_m) {
    return fail("loop_height_m leaves no block inside the loop");
  }
  if (kind == Kind::kLoop && length_m < 2.0 * corridor_width_m + 2.0 * wall_thickness_m) {
    return fail("length_m leaves no block inside the loop");
  }
  if (length_m / resolution_m * (loop_height_m + 10.0) / resolution_m > 1e9) {
    return fail("the map would exceed 1e9 cells");
  }
  return true;
}

World GenerateWorld(const GeneratedWorldOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("world generation: " + why);
  const bool loop = options.kind == GeneratedWorldOptions::Kind::kLoop;

  World world;
  world.name = loop ? "loop" : "corridor";
  world.map = Rasterize(loop ? LoopRects(options) : CorridorRects(options), options.resolution_m,
                        options.wall_thickness_m);
  int number = 1;
  for (const WallMount& mount : loop ? LoopMounts(options) : CorridorMounts(options)) {
    world.cameras.push_back(
        MountCamera(world.map, mount, options.wall_thickness_m, options.camera_height_m, number++));
  }
  world.target = MastTarget();
  world.start_pose_map_robot =
      Pose2(std::min(1.0, 0.25 * options.length_m), 0.5 * options.corridor_width_m, 0.0);
  world.robot_radius_m = std::min(0.25, 0.3 * options.corridor_width_m);

  // A SICK-like laser: 361 beams over 180 deg, 8 m. Stachniss et al. 2005
  // ran the corridor experiment with a very short range to make it hard; a
  // world file's laser.max_range reproduces that.
  world.laser = LaserSpec();
  world.laser.beams = 361;
  world.laser.fov_rad = M_PI;
  world.laser.max_range_m = 8.0;
  world.laser.range_noise_stddev_m = 0.01;
  world.laser.rate_hz = 5.0;
  // Moderate wheel odometry: per 0.1 s step at 0.5 m/s about 2% of the
  // distance and 0.6 deg/m of heading drift (standard deviations).
  world.odometry_noise.alphas = {0.03, 0.005, 0.03, 0.005};
  world.pixel_noise_stddev_px = 0.5;
  world.max_view_angle_rad = 75.0 * M_PI / 180.0;
  world.camera_rate_hz = 10.0;
  return world;
}

}  // namespace sightline::sim
