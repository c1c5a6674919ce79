// The simulator. Motion: a differential-drive robot that turns in place and
// drives straight (exact integration of constant (v, w) over each control
// step). Odometry: the sampling form of the odometry motion model of
// Thrun, Burgard, Fox, "Probabilistic Robotics" (2005), Sec. 5.4, Table 5.6,
// applied to the true motion of every control step. Laser: ray casting in the
// true map plus Gaussian range noise. Cameras: pinhole + radial-tangential
// projection of the target's tag corners plus Gaussian pixel noise, with the
// visibility tests Meger et al. 2008 need for a fiducial target seen by wall
// cameras (in the image, in range, facing the camera, not behind a wall).
#include "frontends/sim/simulator.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <string>
#include <utility>

#include "estimation/geometry/error.h"

namespace sightline::sim {

namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

// Cameras are mounted on walls, so the first cells of every line of sight
// from a camera are its own wall (and, in a map built by a laser at robot
// height, whatever clutter sits under it). Occupied cells this close to the
// camera are therefore not occlusions. 0.3 m covers the walls of the shipped
// maps (1-3 cells at 0.05-0.1 m) plus a camera mounted up to 0.1 m off the
// wall face; only a camera put on the wrong side of a wall could be misjudged.
constexpr double kCameraWallClearanceM = 0.3;

// Sub-stream numbers for Rng::Fork. Cameras use a hash of their id, with the
// top bit set so that they cannot collide with these.
constexpr uint64_t kOdometryStream = 1;
constexpr uint64_t kLaserStream = 2;

// FNV-1a: a fixed, platform-independent hash (std::hash is not).
uint64_t HashId(const std::string& id) {
  uint64_t h = 14695981039346656037ULL;
  for (unsigned char c : id) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  return h | (1ULL << 63);
}

// Shortest text that reads back to the same double (PARAM values).
std::string Num(double v) {
  char buf[64];
  const auto result = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, result.ptr);
}

// Positions in messages, to the centimetre.
std::string Point(const Eigen::Vector2d& p) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "(%.2f, %.2f)", p.x(), p.y());
  return buf;
}

// The bounding box (min x, min y, max x, max y) of the undistorted
// normalized coordinates of the image border. A point whose undistorted
// coordinates lie outside it cannot be in the image, even when the
// distortion polynomial, evaluated far outside its calibrated range, folds
// it back onto the image (strong barrel distortion does that).
Eigen::Vector4d UndistortedExtent(const CameraIntrinsics& k) {
  const double w = k.width - 1, h = k.height - 1;
  const bool distorted =
      std::any_of(k.distortion.begin(), k.distortion.end(), [](double c) { return c != 0.0; });
  const int samples = distorted ? 64 : 1;
  Eigen::Vector4d box(
      std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
      -std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity());
  auto add = [&](double u, double v) {
    const Eigen::Vector2d n =
        UndistortNormalized(k, Eigen::Vector2d((u - k.cx) / k.fx, (v - k.cy) / k.fy));
    box[0] = std::min(box[0], n.x());
    box[1] = std::min(box[1], n.y());
    box[2] = std::max(box[2], n.x());
    box[3] = std::max(box[3], n.y());
  };
  for (int i = 0; i <= samples; ++i) {
    const double f = static_cast<double>(i) / samples;
    add(f * w, 0.0);
    add(f * w, h);
    add(0.0, f * h);
    add(w, f * h);
  }
  return box;
}

// Distance from 'p' to the segment [a, b].
double PointSegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                            const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

// Distance from the segment [a, b] to the axis-aligned box [lo, hi]. For
// disjoint convex sets in the plane the closest pair involves a vertex of
// one of them, so the minimum over the segment's end points against the box
// and the box's corners against the segment is exact; an intersection
// (Liang-Barsky clipping) gives zero.
double SegmentBoxDistance(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                          const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
  const Eigen::Vector2d d = b - a;
  double t0 = 0.0, t1 = 1.0;
  bool intersects = true;
  for (int k = 0; k < 2 && intersects; ++k) {
    if (std::abs(d[k]) < 1e-15) {
      intersects = a[k] >= lo[k] && a[k] <= hi[k];
    } else {
      double ta = (lo[k] - a[k]) / d[k], tb = (hi[k] - a[k]) / d[k];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
      intersects = t0 <= t1;
    }
  }
  if (intersects) return 0.0;
  auto point_box = [&](const Eigen::Vector2d& p) {
    return (p - p.cwiseMax(lo).cwiseMin(hi)).norm();
  };
  double best = std::min(point_box(a), point_box(b));
  for (const Eigen::Vector2d& c :
       {lo, hi, Eigen::Vector2d(lo.x(), hi.y()), Eigen::Vector2d(hi.x(), lo.y())}) {
    best = std::min(best, PointSegmentDistance(c, a, b));
  }
  return best;
}

// The first non-free cell (occupied, unknown or outside the map) closer than
// 'radius_m' to the segment [a, b], i.e. touched by the disc swept along it.
std::optional<CellIndex> FirstBlockedCell(const OccupancyMap& map, const Eigen::Vector2d& a,
                                          const Eigen::Vector2d& b, double radius_m) {
  const GridGeometry& g = map.geometry();
  const Eigen::Vector2d margin(radius_m, radius_m);
  const CellIndex lo = g.WorldToCell(a.cwiseMin(b) - margin);
  const CellIndex hi = g.WorldToCell(a.cwiseMax(b) + margin);
  // Cells nearest to 'a' first, so the error names where the robot hits.
  std::optional<CellIndex> blocked;
  double blocked_along = std::numeric_limits<double>::infinity();
  const Eigen::Vector2d dir = (b - a).norm() > 0 ? (b - a).normalized() : Eigen::Vector2d(1, 0);
  for (int y = lo.y; y <= hi.y; ++y) {
    for (int x = lo.x; x <= hi.x; ++x) {
      const CellIndex c{x, y};
      if (map.IsFree(c)) continue;
      const Eigen::Vector2d cell_lo = g.origin_m + g.resolution_m * Eigen::Vector2d(x, y);
      const Eigen::Vector2d cell_hi = cell_lo + Eigen::Vector2d(g.resolution_m, g.resolution_m);
      if (SegmentBoxDistance(a, b, cell_lo, cell_hi) >= radius_m) continue;
      const double along = (g.CellCenter(c) - a).dot(dir);
      if (along < blocked_along) {
        blocked_along = along;
        blocked = c;
      }
    }
  }
  return blocked;
}

}  // namespace

bool SimulatorOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& s) {
    if (why != nullptr) *why = s;
    return false;
  };
  if (!(max_speed_mps > 0.0) || !std::isfinite(max_speed_mps)) {
    return fail("max_speed_mps must be > 0 and finite");
  }
  if (!(max_turn_rate_radps > 0.0) || !std::isfinite(max_turn_rate_radps)) {
    return fail("max_turn_rate_radps must be > 0 and finite");
  }
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) return fail("dt_s must be > 0 and finite");
  if (!std::isfinite(start_time_s)) return fail("start_time_s must be finite");
  if (!(waypoint_tolerance_m >= 0.0) || !std::isfinite(waypoint_tolerance_m)) {
    return fail("waypoint_tolerance_m must be >= 0 and finite");
  }
  return true;
}

void FillRunLogHeader(const World& world, RunLog* log) {
  for (const CameraSpec& c : world.cameras) {
    log->cameras.push_back({c.id, c.intrinsics.width, c.intrinsics.height, c.intrinsics});
    log->true_camera_poses[c.id] = c.pose_map_camera;
  }
  log->target = world.target;
  auto param = [&](const std::string& name, const std::string& value) {
    log->params.emplace_back(name, value);
  };
  const LaserSpec& laser = world.laser;
  if (!world.name.empty()) param("sim_world", world.name);
  if (!world.map_path.empty() && world.map_path.find_first_of(" \t") == std::string::npos) {
    param("sim_map", world.map_path);
  }
  // CARMEN's own names first (carmen.ini), so CARMEN tools read the laser.
  param("robot_front_laser_max", Num(laser.max_range_m));
  param("robot_front_laser_fov", Num(laser.fov_rad * kRadToDeg));
  param("laser_front_laser_resolution", Num(laser.angle_increment_rad() * kRadToDeg));
  param("sim_laser_beams", std::to_string(laser.beams));
  param("sim_laser_range_noise_m", Num(laser.range_noise_stddev_m));
  param("sim_laser_rate_hz", Num(laser.rate_hz));
  param("sim_laser_pose_on_robot", Num(laser.pose_robot_laser.x) + "," +
                                       Num(laser.pose_robot_laser.y) + "," +
                                       Num(laser.pose_robot_laser.yaw * kRadToDeg));
  for (size_t i = 0; i < 4; ++i) {
    param("sim_odometry_alpha" + std::to_string(i + 1), Num(world.odometry_noise.alphas[i]));
  }
  param("sim_robot_radius_m", Num(world.robot_radius_m));
  param("sim_pixel_noise_px", Num(world.pixel_noise_stddev_px));
  param("sim_max_view_angle_deg", Num(world.max_view_angle_rad * kRadToDeg));
  param("sim_camera_rate_hz", Num(world.camera_rate_hz));
}

Simulator::Simulator(const World& world, const SimulatorOptions& options, uint64_t seed)
    : world_(world),
      options_(options),
      rng_(seed),
      odometry_rng_(rng_.Fork(kOdometryStream)),
      laser_rng_(rng_.Fork(kLaserStream)) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("simulator options: " + why);
  const std::string what = "world '" + world_.name + "'";
  if (world_.map.empty()) throw InputError(what + ": the map is empty");
  if (!(world_.robot_radius_m > 0.0)) throw InputError(what + ": robot radius must be > 0");
  if (world_.laser.beams < 1 || !(world_.laser.rate_hz > 0.0) ||
      !(world_.laser.max_range_m > 0.0)) {
    throw InputError(what + ": the laser needs >= 1 beam, a rate > 0 and a range > 0");
  }
  if (!(world_.camera_rate_hz > 0.0)) throw InputError(what + ": camera rate must be > 0");
  if (!world_.odometry_noise.IsValid()) throw InputError(what + ": odometry alphas must be >= 0");
  for (const CameraSpec& c : world_.cameras) {
    if (!c.intrinsics.IsValid()) throw InputError(what + ": camera '" + c.id + "': bad intrinsics");
    camera_rngs_.push_back(rng_.Fork(HashId(c.id)));
    undistorted_extents_.push_back(UndistortedExtent(c.intrinsics));
  }
  pose_map_robot_ = world_.start_pose_map_robot;
  if (!pose_map_robot_.IsFinite()) throw InputError(what + ": the start pose is not finite");
  const Eigen::Vector2d start = pose_map_robot_.translation();
  if (const auto cell = FirstBlockedCell(world_.map, start, start, world_.robot_radius_m)) {
    throw InputError(what + ": the robot (radius " + Num(world_.robot_radius_m) +
                     " m) at the start pose " + Point(start) +
                     " overlaps a cell that is not free, at " +
                     Point(world_.map.geometry().CellCenter(*cell)));
  }
  // The odometry frame coincides with the map frame at the start, so that
  // odometry is directly an initial guess of the map trajectory.
  pose_odom_robot_ = pose_map_robot_;
  time_s_ = options_.start_time_s;
  next_scan_s_ = time_s_;
  next_camera_s_ = time_s_;

  FillRunLogHeader(world_, &log_);
  log_.params.emplace_back("sim_seed", std::to_string(seed));
  log_.params.emplace_back("sim_dt_s", Num(options_.dt_s));
  log_.params.emplace_back("sim_max_speed_mps", Num(options_.max_speed_mps));
  log_.params.emplace_back("sim_max_turn_rate_radps", Num(options_.max_turn_rate_radps));
  // The first readings, at rest at the start pose.
  log_.Add(OdometryReading{time_s_, pose_odom_robot_, 0.0, 0.0, 0.0});
  log_.Add(TruePose{time_s_, pose_map_robot_, pose_odom_robot_});
  EmitSensors();
}

void Simulator::CheckSegment(const Eigen::Vector2d& to, size_t index, size_t count) const {
  const std::string which =
      "waypoint " + std::to_string(index + 1) + " of " + std::to_string(count) + " " + Point(to);
  if (!to.allFinite()) throw InputError(which + ": position is not finite");
  const Eigen::Vector2d from = pose_map_robot_.translation();
  if (const auto cell = FirstBlockedCell(world_.map, from, to, world_.robot_radius_m)) {
    const int8_t v =
        world_.map.geometry().Contains(*cell) ? world_.map.at(*cell) : OccupancyMap::kUnknown;
    const std::string kind = v == OccupancyMap::kUnknown ? "unknown" : "occupied";
    throw InputError(which + ": the path from " + Point(from) +
                     " leaves free space: the robot (radius " + Num(world_.robot_radius_m) +
                     " m) would touch the " + kind + " cell at " +
                     Point(world_.map.geometry().CellCenter(*cell)));
  }
}

void Simulator::DrivePath(const std::vector<Waypoint>& waypoints) {
  for (size_t i = 0; i < waypoints.size(); ++i) DriveToWaypoint(waypoints[i], i, waypoints.size());
}

void Simulator::DriveToWaypoint(const Waypoint& wp, size_t index, size_t count) {
  CheckSegment(wp.position_m, index, count);
  if (wp.yaw_rad && !std::isfinite(*wp.yaw_rad)) {
    throw InputError("waypoint " + std::to_string(index + 1) + ": yaw is not finite");
  }
  const Eigen::Vector2d d = wp.position_m - pose_map_robot_.translation();
  if (d.norm() > options_.waypoint_tolerance_m) {
    TurnTo(std::atan2(d.y(), d.x()));
    DriveTo(wp.position_m);
  }
  if (wp.yaw_rad) TurnTo(*wp.yaw_rad);
}

void Simulator::TurnTo(double yaw_rad) {
  const double max_step = options_.max_turn_rate_radps * options_.dt_s;
  while (true) {
    const double error = NormalizeAngle(yaw_rad - pose_map_robot_.yaw);
    if (std::abs(error) < 1e-9) return;
    Step(0.0, std::clamp(error, -max_step, max_step) / options_.dt_s, options_.dt_s);
  }
}

void Simulator::DriveTo(const Eigen::Vector2d& position_m) {
  // The heading points at the goal, so straight steps reach it; the last
  // step is shortened to land on it (constant dt, lower speed).
  const double max_step = options_.max_speed_mps * options_.dt_s;
  double remaining = (position_m - pose_map_robot_.translation()).norm();
  while (remaining > 1e-9) {
    const double step = std::min(max_step, remaining);
    Step(step / options_.dt_s, 0.0, options_.dt_s);
    remaining -= step;
  }
}

void Simulator::Step(double v_mps, double w_radps, double dt_s) {
  // Exact integration of constant (v, w): an arc of radius v/w.
  const double dyaw = w_radps * dt_s;
  const Pose2 motion =
      std::abs(dyaw) < 1e-12
          ? Pose2(v_mps * dt_s, 0.0, 0.0)
          : Pose2(v_mps / w_radps * std::sin(dyaw), v_mps / w_radps * (1.0 - std::cos(dyaw)), dyaw);
  pose_map_robot_ = pose_map_robot_ * motion;

  // Probabilistic Robotics Table 5.6: the relative motion as rot1, trans,
  // rot2, each corrupted by zero-mean noise whose variance grows with the
  // motion (alpha1..alpha4). For a turn in place rot1 is defined as 0.
  const auto& a = world_.odometry_noise.alphas;
  const double trans = std::hypot(motion.x, motion.y);
  const double rot1 = trans > 1e-12 ? std::atan2(motion.y, motion.x) : 0.0;
  const double rot2 = NormalizeAngle(motion.yaw - rot1);
  const double sd_rot1 = std::sqrt(a[0] * rot1 * rot1 + a[1] * trans * trans);
  const double sd_trans = std::sqrt(a[2] * trans * trans + a[3] * (rot1 * rot1 + rot2 * rot2));
  const double sd_rot2 = std::sqrt(a[0] * rot2 * rot2 + a[1] * trans * trans);
  // Always three draws, so the stream does not depend on the motion.
  const double rot1_hat = rot1 - odometry_rng_.Gaussian(0.0, sd_rot1);
  const double trans_hat = trans - odometry_rng_.Gaussian(0.0, sd_trans);
  const double rot2_hat = rot2 - odometry_rng_.Gaussian(0.0, sd_rot2);
  pose_odom_robot_ = pose_odom_robot_ * Pose2(trans_hat * std::cos(rot1_hat),
                                              trans_hat * std::sin(rot1_hat), rot1_hat + rot2_hat);

  ++steps_;
  time_s_ = options_.start_time_s + static_cast<double>(steps_) * options_.dt_s;
  distance_m_ += trans;
  // Velocities as the wheel encoders measure them.
  log_.Add(OdometryReading{time_s_, pose_odom_robot_, trans_hat / dt_s,
                           (rot1_hat + rot2_hat) / dt_s, 0.0});
  log_.Add(TruePose{time_s_, pose_map_robot_, pose_odom_robot_});
  EmitSensors();
}

void Simulator::EmitSensors() {
  // Sensor clocks tick at their own rates; a reading is taken at the first
  // control step at or after each tick (tolerance for rounding of the sum).
  const double eps = 1e-6 * options_.dt_s;
  if (time_s_ + eps >= next_scan_s_) {
    if (options_.simulate_laser) log_.Add(SimulateScan());
    while (next_scan_s_ <= time_s_ + eps) next_scan_s_ += 1.0 / world_.laser.rate_hz;
  }
  if (time_s_ + eps >= next_camera_s_) {
    if (options_.simulate_cameras) {
      for (const TargetDetection& d : SimulateDetections()) log_.Add(d);
    }
    while (next_camera_s_ <= time_s_ + eps) next_camera_s_ += 1.0 / world_.camera_rate_hz;
  }
}

LaserScan SimulateScanAt(const World& world, const Pose2& pose_map_robot,
                         const Pose2& pose_odom_robot, double time_s, Rng* rng) {
  const LaserSpec& laser = world.laser;
  LaserScan scan;
  scan.time_s = time_s;
  scan.angle_min_rad = laser.angle_min_rad();
  scan.angle_increment_rad = laser.angle_increment_rad();
  scan.max_range_m = laser.max_range_m;
  scan.accuracy_m = laser.range_noise_stddev_m;
  scan.pose_odom_robot = pose_odom_robot;
  scan.pose_odom_laser = pose_odom_robot * laser.pose_robot_laser;
  const Pose2 pose_map_laser = pose_map_robot * laser.pose_robot_laser;
  // A return never reads as "no return" because of noise, nor as negative.
  const double max_return = std::nextafter(laser.max_range_m, 0.0);
  scan.ranges_m.resize(static_cast<size_t>(laser.beams));
  for (size_t i = 0; i < scan.ranges_m.size(); ++i) {
    // Unknown cells of the world map (a floor plan's grey: solid building or
    // outside) stop the beam like walls, so the robot never maps outside.
    const double range =
        world.map.CastRay(pose_map_laser.translation(), pose_map_laser.yaw + scan.BeamAngle(i),
                          laser.max_range_m, /*unknown_blocks=*/true);
    const double noise = rng->Gaussian(0.0, laser.range_noise_stddev_m);
    scan.ranges_m[i] =
        range >= laser.max_range_m ? laser.max_range_m : std::clamp(range + noise, 0.0, max_return);
  }
  return scan;
}

LaserScan Simulator::SimulateScan() {
  return SimulateScanAt(world_, pose_map_robot_, pose_odom_robot_, time_s_, &laser_rng_);
}

std::vector<TargetDetection> Simulator::SimulateDetections() {
  std::vector<TargetDetection> out;
  for (size_t i = 0; i < world_.cameras.size(); ++i) {
    const CameraSpec& camera = world_.cameras[i];
    for (const TargetTag& tag : world_.target.tags) {
      TargetDetection d;
      if (!VisibleCorners(camera, tag, &d.corners_px)) continue;
      for (Eigen::Vector2d& c : d.corners_px) {
        c.x() += camera_rngs_[i].Gaussian(0.0, world_.pixel_noise_stddev_px);
        c.y() += camera_rngs_[i].Gaussian(0.0, world_.pixel_noise_stddev_px);
      }
      d.time_s = time_s_;
      d.camera_id = camera.id;
      d.tag_id = tag.id;
      out.push_back(std::move(d));
    }
  }
  return out;
}

bool Simulator::VisibleCorners(const CameraSpec& camera, const TargetTag& tag,
                               std::array<Eigen::Vector2d, 4>* corners) const {
  const Pose3 pose_map_tag = Pose3FromPose2(pose_map_robot_) * tag.pose_robot_tag;
  const Eigen::Vector3d tag_centre = pose_map_tag.translation();
  const Eigen::Vector3d camera_position = camera.pose_map_camera.translation();
  const Eigen::Vector3d to_camera = camera_position - tag_centre;
  const double distance = to_camera.norm();
  if (!(distance <= camera.max_detection_range_m) || distance < 1e-9) return false;
  // The printed face looks along -z of the tag frame.
  const Eigen::Vector3d face_normal = -pose_map_tag.linear().col(2);
  if (!(face_normal.dot(to_camera) > distance * std::cos(world_.max_view_angle_rad))) {
    return false;
  }

  Eigen::Vector4d extent;
  bool cached = false;
  for (size_t i = 0; i < world_.cameras.size() && !cached; ++i) {
    if (&world_.cameras[i] == &camera) {
      extent = undistorted_extents_[i];
      cached = true;
    }
  }
  if (!cached) extent = UndistortedExtent(camera.intrinsics);

  const Pose3 pose_camera_tag = camera.pose_map_camera.inverse() * pose_map_tag;
  const auto corners_in_tag = TargetModel::TagCornersInTag(tag.size_m);
  std::array<Eigen::Vector2d, 4> uv;
  for (size_t k = 0; k < 4; ++k) {
    const Eigen::Vector3d p = pose_camera_tag * corners_in_tag[k];
    if (!(p.z() > 1e-6)) return false;
    const double xn = p.x() / p.z(), yn = p.y() / p.z();
    if (xn < extent[0] || yn < extent[1] || xn > extent[2] || yn > extent[3]) return false;
    if (!Project(camera.intrinsics, p, &uv[k]) || !camera.intrinsics.InImage(uv[k])) return false;
  }
  for (size_t k = 0; k < 4; ++k) {
    if ((uv[k] - uv[(k + 1) % 4]).norm() < world_.min_tag_size_px) return false;
  }

  // Occlusion by walls, on the 2D map (the target and the cameras are above
  // the laser plane, but walls are floor to ceiling).
  const Eigen::Vector2d from = camera_position.head<2>();
  const Eigen::Vector2d to = tag_centre.head<2>();
  const Eigen::Vector2d d = to - from;
  if (d.norm() > kCameraWallClearanceM &&
      !world_.map.LineOfSight(from + kCameraWallClearanceM * d.normalized(), to)) {
    return false;
  }
  *corners = uv;
  return true;
}

}  // namespace sightline::sim
