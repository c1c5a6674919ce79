#include "estimation/laser_graph/laser_graph.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>

#include "estimation/geometry/error.h"
#include "estimation/geometry/parallel.h"
#include "estimation/rbpf/motion_model.h"
#include "estimation/smoother/run_log_smoother.h"

namespace sightline::laser_graph {

namespace {

bool Finite(double v) { return std::isfinite(v); }

// A dense likelihood field over a rectangle of cells: exp(-d^2 / 2 sigma^2),
// d the distance from the cell centre to the nearest wall hit of the submap
// (Olson 2009's rasterized cost table, without the lookup-table
// decimation).
struct Field {
  CellIndex lo;
  int width = 0, height = 0;
  double resolution = 0.05;
  std::vector<float> v;
  std::vector<uint8_t> occupied;
  float At(int x, int y) const {
    x -= lo.x;
    y -= lo.y;
    if (x < 0 || y < 0 || x >= width || y >= height) return 0.0f;
    return v[static_cast<size_t>(y) * width + x];
  }
  bool Occupied(int x, int y) const {
    x -= lo.x;
    y -= lo.y;
    if (x < 0 || y < 0 || x >= width || y >= height) return false;
    return occupied[static_cast<size_t>(y) * width + x] != 0;
  }
};

Field BuildField(const grid::OccupancyGrid& map, double sigma_m, double pad_m) {
  Field f;
  f.resolution = map.resolution_m();
  CellIndex lo, hi;
  if (!map.Bounds(&lo, &hi)) return f;
  const int pad = static_cast<int>(std::ceil(pad_m / f.resolution));
  f.lo = {lo.x - pad, lo.y - pad};
  f.width = hi.x - lo.x + 1 + 2 * pad;
  f.height = hi.y - lo.y + 1 + 2 * pad;
  f.v.assign(static_cast<size_t>(f.width) * f.height, 0.0f);
  f.occupied.assign(f.v.size(), 0);
  const int r = static_cast<int>(std::ceil(3.0 * sigma_m / f.resolution));
  const double k = -0.5 / (sigma_m * sigma_m);
  for (int y = lo.y; y <= hi.y; ++y) {
    for (int x = lo.x; x <= hi.x; ++x) {
      const CellIndex c{x, y};
      if (!map.IsOccupied(c)) continue;
      f.occupied[static_cast<size_t>(y - f.lo.y) * f.width + (x - f.lo.x)] = 1;
      const Eigen::Vector2d hit = map.HitPosition(c);
      for (int dy = -r; dy <= r; ++dy) {
        for (int dx = -r; dx <= r; ++dx) {
          const int fx = x + dx - f.lo.x, fy = y + dy - f.lo.y;
          if (fx < 0 || fy < 0 || fx >= f.width || fy >= f.height) continue;
          const Eigen::Vector2d centre = map.CellCenter({x + dx, y + dy});
          const float val = static_cast<float>(std::exp(k * (centre - hit).squaredNorm()));
          float& cell = f.v[static_cast<size_t>(fy) * f.width + fx];
          cell = std::max(cell, val);
        }
      }
    }
  }
  // (Scoring beams that end in space the submap saw free was tried too: on
  // the hospital drive it changed no match, the submaps' walls being
  // partly cleared by grazing beams.)
  return f;
}

struct Attempt {
  int j = 0, i = 0;
};

// How many beams of the keyframes' scans (every beam_step-th) pass through
// a wall of the map rendered from them all at their poses, short of their own
// end: the double walls a wrongly placed stretch of trajectory leaves where
// it revisits mapped ground (a map consistency measure as in the
// "through-wall" test of GMapping's likelihood, here over the whole map).
int64_t ThroughWallBeams(const std::vector<Keyframe>& kf, const grid::GridOptions& grid,
                         int beam_step) {
  std::vector<Pose2> poses;
  poses.reserve(kf.size());
  for (const Keyframe& f : kf) poses.push_back(f.pose_map_robot);
  const grid::OccupancyGrid map = RenderMap(kf, poses, grid);
  GridGeometry g;
  g.resolution_m = grid.resolution_m;
  const double short_of_end = 2.0 * grid.resolution_m;
  int64_t through = 0;
  for (size_t k = 0; k < kf.size(); ++k) {
    const LaserScan& s = *kf[k].scan;
    const Pose2 laser = poses[k] * s.pose_robot_laser();
    const Eigen::Vector2d origin = laser.translation();
    for (size_t b = 0; b < s.ranges_m.size(); b += static_cast<size_t>(beam_step)) {
      const double r = s.ranges_m[b];
      if (!(r > short_of_end) || !(r < s.max_range_m)) continue;
      const double a = laser.yaw + s.BeamAngle(b);
      const Eigen::Vector2d to =
          origin + (r - short_of_end) * Eigen::Vector2d(std::cos(a), std::sin(a));
      bool hit = false;
      TraverseSegment(g, origin, to, [&](const CellIndex& c) {
        hit = map.IsOccupied(c);
        return !hit;
      });
      through += hit ? 1 : 0;
    }
  }
  return through;
}

// The keyframes with the steps in 'slips' taking the odometry's translation
// (their turn stays the filter's) and everything after each moving with it.
std::vector<Keyframe> UndoSlips(const std::vector<Keyframe>& input, const std::vector<int>& slips) {
  std::vector<Keyframe> out = input;
  size_t next = 0;
  for (size_t k = 1; k < input.size(); ++k) {
    const bool slip = next < slips.size() && slips[next] == static_cast<int>(k);
    if (slip) ++next;
    Pose2 step = Between(input[k - 1].pose_map_robot, input[k].pose_map_robot);
    if (slip) {
      const Pose2 odometry =
          Between(input[k - 1].scan->pose_odom_robot, input[k].scan->pose_odom_robot);
      step = Pose2(odometry.x, odometry.y, step.yaw);
    }
    out[k].pose_map_robot = out[k - 1].pose_map_robot * step;
  }
  return out;
}

struct SearchOutcome {
  bool matched = false;
  bool ambiguous = false;
  bool disagreed = false;  // the two ways gave different relative poses
  LoopClosure closure;
};

Eigen::Matrix3d UniformInformation(const Pose2& rel, const LaserGraphOptions& o) {
  const double d = rel.translation().norm();
  const double st = o.sequential_sigma_m + o.sequential_sigma_per_m * d;
  const double sr = o.sequential_sigma_rad + o.sequential_sigma_rad_per_m * d +
                    o.sequential_sigma_rad_per_rad * std::abs(rel.yaw);
  return Eigen::Vector3d(1.0 / (st * st), 1.0 / (st * st), 1.0 / (sr * sr)).asDiagonal();
}

// The information of the sequential edge k -> k+1 from matching k+1's scan
// against the submap of the keyframes before it (see the options).
Eigen::Matrix3d MatchedInformation(const std::vector<Keyframe>& kf, int k,
                                   const grid::GridOptions& grid_options,
                                   const LaserGraphOptions& o, Pose2* matched) {
  grid::OccupancyGrid submap(grid_options);
  for (int m = std::max(0, k - o.sequential_submap_keyframes + 1); m <= k; ++m) {
    const LaserScan& s = *kf[m].scan;
    submap.IntegrateScan(s.ranges_m, s.angle_min_rad, s.angle_increment_rad, s.max_range_m,
                         kf[m].pose_map_robot * s.pose_robot_laser());
  }
  const rbpf::ScanMatcher matcher(o.matcher);
  const rbpf::PreparedScan scan = matcher.Prepare(*kf[k + 1].scan, grid_options.resolution_m);
  const Pose2& at = kf[k + 1].pose_map_robot;
  const Eigen::Matrix3d prior = Eigen::Vector3d(1.0 / std::pow(o.sequential_prior_sigma_m, 2),
                                                1.0 / std::pow(o.sequential_prior_sigma_m, 2),
                                                1.0 / std::pow(o.sequential_prior_sigma_rad, 2))
                                    .asDiagonal();
  Eigen::Matrix3d information = prior;
  *matched = Between(kf[k].pose_map_robot, at);
  if (scan.size() > 0) {
    const rbpf::MapEstimate e =
        matcher.MapRefine(submap, scan, at, at, prior, o.sequential_information_scale);
    information = e.information;
    if (e.pose.IsFinite()) *matched = Between(kf[k].pose_map_robot, e.pose);
  }
  // Map-frame (x, y, yaw) -> the edge's error frame (g2o: the translation
  // error in the frame of keyframe k+1, to first order).
  Eigen::Matrix3d cov = information.inverse();
  if (!cov.allFinite()) cov = prior.inverse();
  Eigen::Matrix3d j = Eigen::Matrix3d::Identity();
  j.topLeftCorner<2, 2>() = Eigen::Rotation2Dd(at.yaw).toRotationMatrix().transpose();
  cov = j * cov * j.transpose();
  cov += Eigen::Vector3d(o.sequential_floor_sigma_m * o.sequential_floor_sigma_m,
                         o.sequential_floor_sigma_m * o.sequential_floor_sigma_m,
                         o.sequential_floor_sigma_rad * o.sequential_floor_sigma_rad)
             .asDiagonal();
  return cov.inverse();
}

// g2o's EdgeSE2 error of 'measurement' between a and b (factors.h).
double EdgeChi2(const Pose2& a, const Pose2& b, const Pose2& measurement,
                const Eigen::Matrix3d& information) {
  const Pose2 rel = Between(a, b);
  const Eigen::Vector2d dt = Eigen::Rotation2Dd(measurement.yaw).toRotationMatrix().transpose() *
                             (rel.translation() - measurement.translation());
  const Eigen::Vector3d e(dt.x(), dt.y(), NormalizeAngle(rel.yaw - measurement.yaw));
  return e.dot(information * e);
}

// Matches keyframe 'probe''s scan against the submap of the keyframes
// around 'center' whose distance along the trajectory lies in
// [min_along, max_along]. The closure's measurement is center^-1 probe.
SearchOutcome SearchOne(const std::vector<Keyframe>& kf, const std::vector<double>& along,
                        int center, int probe, double min_along, double max_along,
                        const grid::GridOptions& grid_options, const LaserGraphOptions& o) {
  SearchOutcome out;
  // The submap: keyframes around j, all well before i along the trajectory.
  grid::OccupancyGrid submap(grid_options);
  const int n = static_cast<int>(kf.size());
  for (int k = std::max(0, center - o.submap_keyframes);
       k <= std::min(n - 1, center + o.submap_keyframes); ++k) {
    if (along[k] < min_along || along[k] > max_along) continue;
    const LaserScan& s = *kf[k].scan;
    submap.IntegrateScan(s.ranges_m, s.angle_min_rad, s.angle_increment_rad, s.max_range_m,
                         kf[k].pose_map_robot * s.pose_robot_laser());
  }
  const Field field = BuildField(submap, o.field_sigma_m, o.search_m + 1.0);
  if (field.width == 0) return out;

  const rbpf::ScanMatcher matcher(o.matcher);
  const rbpf::PreparedScan scan = matcher.Prepare(*kf[probe].scan, grid_options.resolution_m);
  const Eigen::Vector2d origin = kf[probe].scan->pose_robot_laser().translation();
  std::vector<Eigen::Vector2d> pts, before;
  for (size_t b = 0; b < scan.size(); b += static_cast<size_t>(o.search_beam_step)) {
    pts.push_back(scan.end_points_robot[b]);
    // Three cells back along the beam: clear of the wall's own blur of hits
    // (the matcher's free points, sqrt(2) cells back, often are not).
    const Eigen::Vector2d& e = scan.end_points_robot[b];
    before.push_back(e - 3.0 * grid_options.resolution_m * (e - origin).normalized());
  }
  if (pts.size() < 10) return out;

  const double res = field.resolution;
  const int nt = static_cast<int>(std::round(o.search_m / res));
  const int side = 2 * nt + 1;
  const int ny = static_cast<int>(std::round(o.search_rad / o.search_step_rad));
  const float penalty = static_cast<float>(-o.through_wall_penalty);
  std::vector<float> best(static_cast<size_t>(side) * side,
                          -std::numeric_limits<float>::infinity());
  std::vector<int> best_yaw(best.size(), 0);
  const Pose2 x0 = kf[probe].pose_map_robot;
  std::vector<int> cx(pts.size()), cy(pts.size()), fx(pts.size()), fy(pts.size());
  for (int iy = -ny; iy <= ny; ++iy) {
    const double yaw = x0.yaw + iy * o.search_step_rad;
    const Eigen::Rotation2Dd rot(yaw);
    for (size_t b = 0; b < pts.size(); ++b) {
      const Eigen::Vector2d q = rot * pts[b] + x0.translation();
      cx[b] = static_cast<int>(std::floor(q.x() / res));
      cy[b] = static_cast<int>(std::floor(q.y() / res));
      const Eigen::Vector2d f = rot * before[b] + x0.translation();
      fx[b] = static_cast<int>(std::floor(f.x() / res));
      fy[b] = static_cast<int>(std::floor(f.y() / res));
    }
    for (int dy = -nt; dy <= nt; ++dy) {
      for (int dx = -nt; dx <= nt; ++dx) {
        float sum = 0.0f;
        for (size_t b = 0; b < pts.size(); ++b) {
          // A beam that passed through a wall of the submap to reach its
          // end point (the cell before it is occupied: GMapping's rule) sees
          // that wall from its other side.
          sum +=
              field.Occupied(fx[b] + dx, fy[b] + dy) ? penalty : field.At(cx[b] + dx, cy[b] + dy);
        }
        const size_t idx = static_cast<size_t>(dy + nt) * side + (dx + nt);
        if (sum > best[idx]) {
          best[idx] = sum;
          best_yaw[idx] = iy;
        }
      }
    }
  }
  const size_t top = static_cast<size_t>(std::max_element(best.begin(), best.end()) - best.begin());
  const double top_score = best[top] / static_cast<double>(pts.size());
  LoopClosure& c = out.closure;
  c.from = center;
  c.to = probe;
  c.score = top_score;
  if (top_score < o.min_score) return out;
  // The near-best set: offsets scoring at least near_best of the peak. Its
  // spread is the match's uncertainty (Olson 2009, Sec. IV-C, estimates the
  // covariance from the same cost surface): a blob where the scan fits one
  // place only, a line along a featureless corridor (the scan fits all along
  // it: nothing is known along it, everything across).
  const float cut = static_cast<float>(o.near_best) * best[top];
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  Eigen::Matrix2d second = Eigen::Matrix2d::Zero();
  int count = 0;
  for (int dy = -nt; dy <= nt; ++dy)
    for (int dx = -nt; dx <= nt; ++dx) {
      const size_t idx = static_cast<size_t>(dy + nt) * side + (dx + nt);
      if (best[idx] < cut) continue;
      const Eigen::Vector2d v(dx * res, dy * res);
      mean += v;
      second += v * v.transpose();
      ++count;
    }
  mean /= count;
  Eigen::Matrix2d cov = second / count - mean * mean.transpose();
  cov += Eigen::Matrix2d::Identity() * (res * res / 12.0);  // the search's quantization
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
  c.sigma_across_m = std::sqrt(std::max(0.0, eig.eigenvalues()(0)));
  c.sigma_along_m = std::sqrt(std::max(0.0, eig.eigenvalues()(1)));
  if (c.sigma_along_m > o.max_sigma_m) {
    out.ambiguous = true;  // it fits along a line or in several places
    return out;
  }
  const int tx = static_cast<int>(top % side) - nt, ty = static_cast<int>(top / side) - nt;
  const Pose2 found(x0.x + tx * res, x0.y + ty * res, x0.yaw + best_yaw[top] * o.search_step_rad);
  // Polish: point-to-line Gauss-Newton against the submap, with the search's
  // uncertainty as the prior (it keeps a featureless direction where the
  // search put it).
  Eigen::Matrix3d prior = Eigen::Matrix3d::Zero();
  prior.topLeftCorner<2, 2>() = cov.inverse();
  prior(2, 2) = 1.0 / std::pow(o.search_step_rad, 2);
  const rbpf::MapEstimate refined = matcher.MapRefine(submap, scan, found, found, prior, 1.0);
  const Pose2 pose =
      refined.pose.IsFinite() && (refined.pose.translation() - found.translation()).norm() < 0.2
          ? refined.pose
          : found;
  const rbpf::MatchEvaluation ev = matcher.Evaluate(submap, scan, pose);
  c.matched_fraction = scan.size() > 0 ? static_cast<double>(ev.matched) / scan.size() : 0.0;
  if (c.matched_fraction < o.min_matched_fraction) return out;
  c.measurement = Between(kf[center].pose_map_robot, pose);
  c.correction_m = (pose.translation() - x0.translation()).norm();
  // The edge's information, in the frame of keyframe j (g2o's error is the
  // translation error rotated into the measurement's frame: R_meas^T R_j^T).
  const Eigen::Matrix2d r =
      Eigen::Rotation2Dd(kf[center].pose_map_robot.yaw + c.measurement.yaw).toRotationMatrix();
  const Eigen::Matrix2d cov_edge =
      r.transpose() * (cov + Eigen::Matrix2d::Identity() * o.loop_sigma_m * o.loop_sigma_m) * r;
  c.information.setZero();
  c.information.topLeftCorner<2, 2>() = cov_edge.inverse();
  c.information(2, 2) = 1.0 / (o.loop_sigma_rad * o.loop_sigma_rad);
  out.matched = true;
  return out;
}

// The closure between an earlier keyframe j and a later one i, found both
// ways: i's scan in the submap around j and j's scan in the submap around i.
// A right match gives the same relative pose both ways; a scan that sees
// what its submap does not contain (the same hall seen facing the other way
// by a 180 deg laser, or the room beside it through a wall) fits at some
// offset one way and at another the other way (a reciprocal check, as
// Olson 2009's and Hess et al. 2016's verification by a second match).
SearchOutcome Search(const std::vector<Keyframe>& kf, const std::vector<double>& along,
                     const Attempt& a, const grid::GridOptions& grid_options,
                     const LaserGraphOptions& o) {
  const double half = 0.5 * o.min_loop_separation_m;
  SearchOutcome forward = SearchOne(kf, along, a.j, a.i, -std::numeric_limits<double>::infinity(),
                                    along[a.i] - half, grid_options, o);
  if (!forward.matched) return forward;
  const SearchOutcome backward =
      SearchOne(kf, along, a.i, a.j, along[a.j] + half, std::numeric_limits<double>::infinity(),
                grid_options, o);
  if (!backward.matched) return backward;
  const Pose2 disagreement = forward.closure.measurement * backward.closure.measurement;
  forward.closure.reciprocal_m = disagreement.translation().norm();
  forward.closure.reciprocal_rad = std::abs(disagreement.yaw);
  if (forward.closure.reciprocal_m > o.max_reciprocal_m ||
      forward.closure.reciprocal_rad > o.max_reciprocal_rad) {
    forward.matched = false;
    forward.disagreed = true;
  }
  return forward;
}

}  // namespace

LaserGraphOptions::LaserGraphOptions() {
  solver.trust_region = smoother::SmootherOptions::TrustRegion::kLevenbergMarquardt;
  solver.max_iterations = 50;
}

bool LaserGraphOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why != nullptr) *why = m;
    return false;
  };
  for (double v : {sequential_sigma_m, sequential_sigma_rad, loop_sigma_m, loop_sigma_rad,
                   sequential_information_scale, sequential_prior_sigma_m,
                   sequential_prior_sigma_rad, sequential_floor_sigma_m, sequential_floor_sigma_rad,
                   field_sigma_m, search_step_rad, attempt_spacing_m, max_sigma_m}) {
    if (!Finite(v) || v <= 0.0) return fail("noise, step and spacing options must be > 0");
  }
  if (!Finite(slip_gate_chi2)) return fail("slip_gate_chi2 must be finite (<= 0: off)");
  if (!Finite(slip_min_step_m) || slip_min_step_m < 0.0)
    return fail("slip_min_step_m must be >= 0");
  if (slip_merge_keyframes < 0 || slip_beam_step < 1)
    return fail("slip_merge_keyframes must be >= 0 and slip_beam_step >= 1");
  for (double a : slip_motion_alphas) {
    if (!Finite(a) || a < 0.0) return fail("slip_motion_alphas must be >= 0");
  }
  for (double v : {sequential_sigma_per_m, sequential_sigma_rad_per_m, sequential_sigma_rad_per_rad,
                   min_loop_separation_m, max_loop_distance_m, search_m, search_rad, min_score,
                   min_matched_fraction, max_loop_chi2, min_novel_chi2, support_radius_m,
                   support_max_m, support_max_rad}) {
    if (!Finite(v) || v < 0.0) return fail("distance, score and bound options must be >= 0");
  }
  if (near_best <= 0.0 || near_best >= 1.0 || !Finite(near_best))
    return fail("near_best must be in (0, 1)");
  if (min_score > 1.0 || min_matched_fraction > 1.0)
    return fail("min_score and min_matched_fraction must be <= 1");
  if (search_m > 5.0 || search_rad > 1.0)
    return fail("search_m must be <= 5 m and search_rad <= 1 rad");
  if (submap_keyframes < 1 || sequential_submap_keyframes < 1 || search_beam_step < 1 ||
      max_rejection_rounds < 0 || threads < 1 || min_novel_support < 0 ||
      max_visits_per_attempt < 1)
    return fail(
        "submap_keyframes, search_beam_step, threads and max_visits_per_attempt must be >= 1, "
        "max_rejection_rounds and min_novel_support >= 0");
  std::string m;
  if (!matcher.IsValid(&m)) return fail("matcher: " + m);
  if (!solver.IsValid(&m)) return fail("solver: " + m);
  return true;
}

LaserGraphResult SmoothLaserGraph(const std::vector<Keyframe>& input, const grid::GridOptions& grid,
                                  const LaserGraphOptions& o, const CameraSource& camera_source) {
  const auto start = std::chrono::steady_clock::now();
  std::string why;
  if (!o.IsValid(&why)) throw InputError("laser graph options: " + why);
  if (!grid.IsValid(&why)) throw InputError("laser graph grid options: " + why);
  LaserGraphResult r;
  const int n = static_cast<int>(input.size());
  for (int k = 0; k < n; ++k) {
    if (input[k].scan == nullptr)
      throw InputError("laser graph: keyframe " + std::to_string(k) + " has no scan");
    if (!input[k].pose_map_robot.IsFinite() || !Finite(input[k].time_s) ||
        !input[k].scan->pose_odom_robot.IsFinite())
      throw InputError("laser graph: keyframe " + std::to_string(k) + " is not finite");
    if (k > 0 && input[k].time_s < input[k - 1].time_s)
      throw InputError("laser graph: keyframe " + std::to_string(k) + " is earlier than " +
                       std::to_string(k - 1));
  }
  // Slips (see the header): from here on, 'kf' is the filter's trajectory
  // with each slipped step replaced by the odometry's.
  std::vector<Keyframe> corrected;
  if (o.slip_gate_chi2 > 0.0) {
    std::vector<int> candidates;
    const rbpf::OdometryMotionModel motion(o.slip_motion_alphas);
    for (int k = 1; k < n; ++k) {
      const Pose2& from = input[k - 1].pose_map_robot;
      const Pose2& odom_from = input[k - 1].scan->pose_odom_robot;
      const Pose2& odom_to = input[k].scan->pose_odom_robot;
      const rbpf::OdometryIncrement u = rbpf::Decompose(odom_from, odom_to);
      if (u.trans < o.slip_min_step_m) continue;
      // The filter's step against the odometry's, along the direction of
      // travel, in standard deviations of the model's translation noise.
      const Pose2 predicted = rbpf::OdometryMotionModel::Predict(from, odom_from, odom_to);
      const Pose2& x = input[k].pose_map_robot;
      const double heading = from.yaw + u.rot1;
      const double along_error =
          (x.x - predicted.x) * std::cos(heading) + (x.y - predicted.y) * std::sin(heading);
      const double variance = motion.Variances(u)[1];
      if (along_error * along_error > o.slip_gate_chi2 * variance) candidates.push_back(k);
    }
    // Each run of slipped steps (a gap of at most slip_merge_keyframes
    // between two) is one hypothesis, tested in time order: it is undone
    // only if the map rendered with it undone has fewer beams through its
    // walls than without. A filter that closed a loop itself by pulling
    // its particles onto the old map in one or two updates leaves a step
    // like a slip's (hospital, nearest-frontier seed 4: 0.25 m short of
    // the odometry, and right); undoing it would shift everything after it
    // off the old map, which its revisits then see through.
    std::vector<std::vector<int>> runs;
    for (int k : candidates) {
      if (runs.empty() || k - runs.back().back() > o.slip_merge_keyframes + 1) runs.emplace_back();
      runs.back().push_back(k);
    }
    if (!runs.empty()) {
      int64_t best = ThroughWallBeams(input, grid, o.slip_beam_step);
      r.slip_through_wall_before = best;
      for (const std::vector<int>& run : runs) {
        std::vector<int> trial = r.slips;
        trial.insert(trial.end(), run.begin(), run.end());
        std::vector<Keyframe> undone = UndoSlips(input, trial);
        const int64_t through = ThroughWallBeams(undone, grid, o.slip_beam_step);
        if (through < best) {
          best = through;
          r.slips = std::move(trial);
          corrected = std::move(undone);
        } else {
          r.slips_kept += static_cast<int>(run.size());
        }
      }
      r.slip_through_wall_after = best;
    }
  }
  const std::vector<Keyframe>& kf = r.slips.empty() ? input : corrected;
  std::vector<double> along(kf.size(), 0.0);
  for (int k = 1; k < n; ++k) {
    along[k] = along[k - 1] +
               (kf[k].pose_map_robot.translation() - kf[k - 1].pose_map_robot.translation()).norm();
  }
  r.poses.reserve(kf.size());
  for (const Keyframe& k : kf) r.poses.push_back(k.pose_map_robot);
  if (n < 2) return r;

  // Candidates: from every attempt_spacing_m of trajectory, the nearest
  // earlier keyframe far enough back along it.
  std::vector<Attempt> attempts;
  double last_attempt = -std::numeric_limits<double>::infinity();
  const double d2 = o.max_loop_distance_m * o.max_loop_distance_m;
  for (int i = 0; i < n; ++i) {
    if (along[i] - last_attempt < o.attempt_spacing_m) continue;
    // The nearest earlier keyframe, and with max_visits_per_attempt > 1 the
    // nearest ones of other visits (at least min_loop_separation_m apart
    // along the trajectory from every one chosen).
    std::vector<std::pair<double, int>> near;
    for (int j = 0; j < i && along[i] - along[j] >= o.min_loop_separation_m; ++j) {
      const double dd =
          (kf[i].pose_map_robot.translation() - kf[j].pose_map_robot.translation()).squaredNorm();
      if (dd < d2) near.push_back({dd, j});
    }
    if (near.empty()) continue;
    std::sort(near.begin(), near.end());
    std::vector<int> chosen;
    for (const auto& [dd, j] : near) {
      if (static_cast<int>(chosen.size()) >= o.max_visits_per_attempt) break;
      bool other_visit = true;
      for (int c : chosen) {
        other_visit = other_visit && std::abs(along[j] - along[c]) >= o.min_loop_separation_m;
      }
      if (other_visit) chosen.push_back(j);
    }
    for (int j : chosen) attempts.push_back({j, i});
    last_attempt = along[i];
  }
  r.attempts = static_cast<int>(attempts.size());
  std::vector<SearchOutcome> outcomes(attempts.size());
  ParallelFor(static_cast<int>(attempts.size()), o.threads,
              [&](int a) { outcomes[a] = Search(kf, along, attempts[a], grid, o); });
  std::vector<LoopClosure> loops;
  for (const SearchOutcome& s : outcomes) {
    if (s.matched) {
      // A closure the filter's trajectory already satisfies is one it made
      // itself: its scan matching saw j's part of the map when it matched
      // i, and its relative pose is then better than the closure's own
      // (a centimetre and a few milliradians of noise, which would bend a
      // right trajectory). Such a closure holds the filter's relative pose
      // instead: without a loop the filter missed, the solution is the
      // filter's trajectory, and with one, these keep the loops the filter
      // did close closed while the graph bends.
      LoopClosure c = s.closure;
      c.initial_chi2 = EdgeChi2(kf[c.from].pose_map_robot, kf[c.to].pose_map_robot, c.measurement,
                                c.information);
      c.novel = c.initial_chi2 >= o.min_novel_chi2;
      c.matched = c.measurement;
      if (!c.novel) {
        c.measurement = Between(kf[c.from].pose_map_robot, kf[c.to].pose_map_robot);
        ++r.agreed;
      }
      loops.push_back(c);
    } else if (s.ambiguous) {
      ++r.refused_ambiguous;
    } else if (s.disagreed) {
      ++r.refused_reciprocal;
    } else {
      ++r.refused_score;
    }
  }

  // A novel closure says the filter missed a loop. One missed loop is seen
  // by every attempt along the stretch where the robot retraced the old
  // place, so a right novel closure has neighbours (attempts from nearby
  // keyframes to nearby keyframes) that found the same correction; a lone
  // one is the signature of a wrong match that happened to clear the bound
  // (on the hospital runs, every lone novel closure near the bound was
  // 0.13-0.21 m off the truth: nearest-frontier seeds 13 and 24, infogain
  // seeds 23 and 28). Each novel closure needs min_novel_support others
  // whose ends lie within support_radius_m of its own along the trajectory
  // and that ask for the same correction of their later keyframe, in the map
  // frame (in the keyframe's own frame the same correction reads differently
  // at different headings), within support_max_m / support_max_rad:
  // pairwise consistency of loop hypotheses, as in Olson 2009,
  // "Recognizing places using spectrally clustered local matches", and the
  // clusters of Latif, Cadena & Neira 2013, "Robust loop closing over
  // time". Lone ones are dropped, not turned into agreed ones.
  if (o.min_novel_support > 0) {
    // The correction a closure asks for: how far, in the map frame, keyframe
    // i moves (and turns) when placed by the closure from keyframe j.
    std::vector<Eigen::Vector3d> correction(loops.size(), Eigen::Vector3d::Zero());
    for (size_t l = 0; l < loops.size(); ++l) {
      const LoopClosure& c = loops[l];
      if (!c.novel) continue;
      const Pose2 placed = kf[c.from].pose_map_robot * c.measurement;
      const Pose2& at = kf[c.to].pose_map_robot;
      correction[l] << placed.x - at.x, placed.y - at.y, NormalizeAngle(placed.yaw - at.yaw);
    }
    std::vector<LoopClosure> kept;
    for (size_t l = 0; l < loops.size(); ++l) {
      const LoopClosure& c = loops[l];
      int support = 0;
      for (size_t m = 0; c.novel && m < loops.size(); ++m) {
        const LoopClosure& d = loops[m];
        if (m == l || !d.novel) continue;
        if (std::abs(along[c.from] - along[d.from]) > o.support_radius_m ||
            std::abs(along[c.to] - along[d.to]) > o.support_radius_m) {
          continue;
        }
        const Eigen::Vector3d diff = correction[l] - correction[m];
        if (diff.head<2>().norm() <= o.support_max_m &&
            std::abs(NormalizeAngle(diff.z())) <= o.support_max_rad) {
          ++support;
        }
      }
      if (c.novel && support < o.min_novel_support) {
        ++r.refused_unsupported;
        continue;
      }
      kept.push_back(c);
    }
    loops = std::move(kept);
  }

  // Without a novel closure every edge holds the filter's relative pose, so
  // the solution is the filter's trajectory: no edge needs weighing and no
  // graph needs solving.
  const bool any_novel =
      std::any_of(loops.begin(), loops.end(), [](const LoopClosure& c) { return c.novel; });
  if (!any_novel && !o.sequential_from_matcher) {
    for (LoopClosure& c : loops) c.accepted = true;
    r.accepted = static_cast<int>(loops.size());
    r.closures = std::move(loops);
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return r;
  }

  // The sequential edges' information.
  std::vector<Eigen::Matrix3d> sequential(kf.size() - 1);
  std::vector<Pose2> sequential_measurement(kf.size() - 1);
  ParallelFor(n - 1, o.threads, [&](int k) {
    const Pose2 filter = Between(kf[k].pose_map_robot, kf[k + 1].pose_map_robot);
    Pose2 matched = filter;
    sequential[k] = o.sequential == LaserGraphOptions::Sequential::kMatched
                        ? MatchedInformation(kf, k, grid, o, &matched)
                        : UniformInformation(filter, o);
    sequential_measurement[k] = o.sequential_from_matcher ? matched : filter;
  });

  // Solve, drop the most inconsistent loop edge, solve again; with cameras
  // (stage 2), from 'initial' and with the camera frames in the graph.
  // Returns false when a solve was not usable.
  std::vector<bool> active(loops.size(), true);
  const auto solve = [&](const CameraConstraints* cameras, const std::vector<Pose2>& initial) {
    for (int round = 0;; ++round) {
      smoother::PoseGraphSmoother graph;
      for (int k = 0; k < n; ++k) graph.AddPose2(k, initial[k]);
      graph.SetConstant(0);
      for (int k = 0; k + 1 < n; ++k) {
        graph.AddRelativePose2(k, k + 1, sequential_measurement[k], sequential[k]);
      }
      int edges = 0;
      for (size_t l = 0; l < loops.size(); ++l) {
        if (!active[l]) continue;
        graph.AddRelativePose2(loops[l].from, loops[l].to, loops[l].measurement,
                               loops[l].information);
        ++edges;
      }
      if (cameras != nullptr) {
        // Cameras n .. n+C-1, the target mount n+C (identity: corners are
        // given on the robot), frame poses from n+C+1.
        const int num_cameras = static_cast<int>(cameras->intrinsics.size());
        for (int c = 0; c < num_cameras; ++c) {
          graph.AddPose3(n + c, cameras->initial_pose_map_camera[static_cast<size_t>(c)]);
        }
        const int target = n + num_cameras;
        graph.AddPose3(target, Pose3::Identity());
        graph.SetConstant(target);
        for (size_t f = 0; f < cameras->frames.size(); ++f) {
          const CameraFrame& fr = cameras->frames[f];
          const int id = target + 1 + static_cast<int>(f);
          graph.AddPose2(id, initial[static_cast<size_t>(fr.keyframe)] * fr.from_keyframe);
          graph.AddRelativePose2(fr.keyframe, id, fr.from_keyframe, fr.information);
          for (const auto& [corner, uv] : fr.corners) {
            graph.AddCornerObservation(id, n + fr.camera, target,
                                       cameras->intrinsics[static_cast<size_t>(fr.camera)], corner,
                                       uv, cameras->pixel_sigma_px, cameras->loss);
          }
          ++edges;
        }
      }
      if (edges > 0) r.solve = graph.Solve(o.solver);
      if (edges > 0 && !r.solve.usable) return false;
      std::vector<Pose2> poses(kf.size());
      for (int k = 0; k < n; ++k) poses[k] = edges > 0 ? graph.pose2(k) : initial[k];
      if (cameras != nullptr) {
        for (size_t c = 0; c < cameras->intrinsics.size(); ++c) {
          r.camera_poses[c] = graph.pose3(n + static_cast<int>(c));
        }
      }
      double worst = -1.0;
      int worst_l = -1;
      for (size_t l = 0; l < loops.size(); ++l) {
        loops[l].chi2 = EdgeChi2(poses[loops[l].from], poses[loops[l].to], loops[l].measurement,
                                 loops[l].information);
        if (active[l] && loops[l].chi2 > worst) {
          worst = loops[l].chi2;
          worst_l = static_cast<int>(l);
        }
      }
      r.poses = poses;
      // An agreed closure holds the filter's relative pose because the two
      // agreed on the filter's trajectory; where the solution has moved away
      // from that trajectory (around a loop the filter missed), its own
      // measurement is the better of the two once it fits the solution
      // better (the filter's relative pose there contains the error the
      // novel closures corrected). Switched closures are solved again.
      int switched = 0;
      if (o.reconsider_agreed && round < o.max_rejection_rounds) {
        for (size_t l = 0; l < loops.size(); ++l) {
          LoopClosure& c = loops[l];
          if (!active[l] || c.novel) continue;
          const double own_chi2 = EdgeChi2(poses[c.from], poses[c.to], c.matched, c.information);
          if (own_chi2 < c.chi2) {
            c.measurement = c.matched;
            c.novel = true;
            c.chi2 = own_chi2;
            --r.agreed;
            ++switched;
          }
        }
      }
      if (switched > 0) continue;
      if (worst_l < 0 || worst <= o.max_loop_chi2 || round >= o.max_rejection_rounds) break;
      active[worst_l] = false;
    }
    return true;
  };
  if (!solve(nullptr, r.poses)) {
    // Keep the filter's trajectory rather than an unconverged solution.
    for (LoopClosure& c : loops) c.accepted = false;
    r.poses.clear();
    for (const Keyframe& k : kf) r.poses.push_back(k.pose_map_robot);
    r.closures = loops;
    r.accepted = 0;
    r.rejected_inconsistent = 0;
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return r;
  }
  // Stage 2: the graph has bent to close a loop the filter missed, but the
  // closures alone cannot say which side of the loop drifted; cameras seen
  // on both sides can. They start from the stage-1 solution (the source's
  // cameras should follow it, e.g. the camera EKF run again on it), and the
  // rejection rounds go on with them. Without a missed loop the solution is
  // the filter's trajectory, which is locally better than anything the
  // camera factors make of it (tools/bench/results/exploration.md, session
  // 13), so they stay out.
  if (camera_source && any_novel) {
    const CameraConstraints cameras = camera_source(r.poses);
    if (cameras.intrinsics.size() != cameras.initial_pose_map_camera.size())
      throw InputError("laser graph: camera intrinsics and initial poses differ in number");
    for (const CameraFrame& f : cameras.frames) {
      if (f.keyframe < 0 || f.keyframe >= n || f.camera < 0 ||
          f.camera >= static_cast<int>(cameras.intrinsics.size())) {
        throw InputError("laser graph: a camera frame names an unknown keyframe or camera");
      }
    }
    r.camera_poses = cameras.initial_pose_map_camera;
    if (!cameras.frames.empty()) {
      const std::vector<Pose2> stage1 = r.poses;
      const std::vector<LoopClosure> loops1 = loops;
      const std::vector<bool> active1 = active;
      const int agreed1 = r.agreed;
      const smoother::SmootherSummary solve1 = r.solve;
      if (solve(&cameras, stage1)) {
        r.cameras_used = true;
      } else {  // keep stage 1
        r.poses = stage1;
        loops = loops1;
        active = active1;
        r.agreed = agreed1;
        r.solve = solve1;
        r.camera_poses = cameras.initial_pose_map_camera;
      }
    }
  }
  for (size_t l = 0; l < loops.size(); ++l) {
    loops[l].accepted = active[l];
    r.accepted += active[l] ? 1 : 0;
    r.rejected_inconsistent += active[l] ? 0 : 1;
  }
  r.closures = std::move(loops);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

CameraConstraints CameraConstraintsFromLog(const RunLog& log, const std::vector<Keyframe>& kf,
                                           const TargetModel& target,
                                           const std::vector<CameraStart>& cameras,
                                           const OdometryNoise& odometry_noise,
                                           double pixel_sigma_px, const Pose2& initial_odometry,
                                           double until_s) {
  CameraConstraints out;
  out.pixel_sigma_px = pixel_sigma_px;
  std::map<std::string, int> index;
  for (const CameraStart& c : cameras) {
    index[c.id] = static_cast<int>(out.intrinsics.size());
    out.intrinsics.push_back(c.intrinsics);
    out.initial_pose_map_camera.push_back(c.initial_pose_map_camera);
  }
  Pose2 odometry = initial_odometry;
  size_t k = 0;  // kf[k - 1] is the last keyframe at or before the frame
  CameraFrame frame;
  std::string frame_camera;
  double frame_time = -std::numeric_limits<double>::infinity();
  const auto flush = [&] {
    if (!frame.corners.empty()) out.frames.push_back(frame);
    frame.corners.clear();
  };
  for (const RunLog::MessageRef& ref : log.order) {
    if (ref.type == RunLog::MessageType::kOdometry) {
      if (log.odometry[ref.index].time_s > until_s) break;
      odometry = log.odometry[ref.index].pose_odom_robot;
      continue;
    }
    if (ref.type != RunLog::MessageType::kDetection) continue;
    const TargetDetection& d = log.detections[ref.index];
    if (d.time_s > until_s) break;
    if (d.camera_id != frame_camera || d.time_s != frame_time) flush();
    frame_camera = d.camera_id;
    frame_time = d.time_s;
    while (k < kf.size() && kf[k].time_s <= d.time_s) ++k;
    const auto cam = index.find(d.camera_id);
    const TargetTag* tag = target.FindTag(d.tag_id);
    if (k == 0 || cam == index.end() || tag == nullptr || kf[k - 1].scan == nullptr) continue;
    const Keyframe& key = kf[k - 1];
    if (frame.corners.empty()) {
      frame.keyframe = static_cast<int>(k - 1);
      frame.camera = cam->second;
      frame.from_keyframe = Between(key.scan->pose_odom_robot, odometry);
      const smoother::RelativeMotion m = smoother::ComposeOdometry(
          {key.scan->pose_odom_robot, odometry}, 0, 1, odometry_noise, 1e-12);
      const Eigen::Matrix3d floor = Eigen::Vector3d(1e-6, 1e-6, 1e-6).asDiagonal();
      frame.information = (m.covariance + floor).inverse();
    }
    const Pose3 robot = Pose3FromPose2(key.pose_map_robot * frame.from_keyframe);
    const Pose3 camera_inverse =
        out.initial_pose_map_camera[static_cast<size_t>(cam->second)].inverse();
    const std::array<Eigen::Vector3d, 4> corners = target.TagCornersInRobot(*tag);
    bool in_front = true;
    for (const Eigen::Vector3d& c : corners) {
      in_front = in_front && (camera_inverse * (robot * c)).z() > 0.1;
    }
    if (!in_front) continue;
    for (size_t i = 0; i < 4; ++i) frame.corners.push_back({corners[i], d.corners_px[i]});
  }
  flush();
  return out;
}

grid::OccupancyGrid RenderMap(const std::vector<Keyframe>& kf, const std::vector<Pose2>& poses,
                              const grid::GridOptions& grid) {
  if (poses.size() != kf.size())
    throw InputError("laser graph: " + std::to_string(poses.size()) + " poses for " +
                     std::to_string(kf.size()) + " keyframes");
  grid::OccupancyGrid map(grid);
  for (size_t k = 0; k < kf.size(); ++k) {
    if (kf[k].scan == nullptr)
      throw InputError("laser graph: keyframe " + std::to_string(k) + " has no scan");
    const LaserScan& s = *kf[k].scan;
    map.IntegrateScan(s.ranges_m, s.angle_min_rad, s.angle_increment_rad, s.max_range_m,
                      poses[k] * s.pose_robot_laser());
  }
  return map;
}

}  // namespace sightline::laser_graph
