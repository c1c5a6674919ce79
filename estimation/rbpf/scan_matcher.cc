#include "estimation/rbpf/scan_matcher.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sightline::rbpf {

bool ScanMatcherOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why != nullptr) *why = m;
    return false;
  };
  if (kernel_cells < 0 || kernel_cells > 5) return fail("kernel_cells must be in [0, 5]");
  if (!(score_sigma_m > 0) || !(likelihood_sigma_m > 0)) return fail("sigmas must be > 0");
  if (!(max_range_m > 0)) return fail("max_range_m must be > 0");
  if (beam_step < 1) return fail("beam_step must be >= 1");
  if (!(linear_step_m > 0) || !(angular_step_rad > 0)) return fail("steps must be > 0");
  if (refinements < 0 || max_evaluations < 1) return fail("refinements/max_evaluations");
  if (!(yaw_search_rad >= 0) || (yaw_search_rad > 0 && !(yaw_search_step_rad > 0))) {
    return fail("yaw_search_rad must be >= 0 and yaw_search_step_rad > 0");
  }
  if (coarse_beam_step < 1) return fail("coarse_beam_step must be >= 1");
  if (!(min_matched_fraction >= 0 && min_matched_fraction <= 1)) {
    return fail("min_matched_fraction must be in [0, 1]");
  }
  return true;
}

PreparedScan ScanMatcher::Prepare(const LaserScan& scan, double resolution_m) const {
  PreparedScan out;
  const Pose2 robot_laser = scan.pose_robot_laser();
  out.end_points_robot.reserve(scan.ranges_m.size() / options_.beam_step + 1);
  out.free_points_robot.reserve(scan.ranges_m.size() / options_.beam_step + 1);
  for (size_t i = 0; i < scan.ranges_m.size(); i += options_.beam_step) {
    const double r = scan.ranges_m[i];
    if (!(r > resolution_m) || r >= scan.max_range_m || r > options_.max_range_m) continue;
    const double a = scan.BeamAngle(i);
    const Eigen::Vector2d dir(std::cos(a), std::sin(a));
    out.end_points_robot.push_back(robot_laser * Eigen::Vector2d(r * dir));
    // GMapping's freeDelta: sqrt(2) cells back, so the point is in another
    // cell whatever the beam's direction.
    out.free_points_robot.push_back(robot_laser *
                                    Eigen::Vector2d((r - M_SQRT2 * resolution_m) * dir));
  }
  return out;
}

MatchEvaluation ScanMatcher::Evaluate(const grid::OccupancyGrid& map, const PreparedScan& scan,
                                      const Pose2& pose) const {
  return Evaluate(map, scan, pose, options_.score_sigma_m, 1);
}

namespace {

// The best match of one beam: the mean hit position of the nearest occupied
// cell within +-k cells of the end point whose cell one step back along the
// beam does not look occupied. Returns false when there is none.
inline bool FindMatch(const grid::OccupancyGrid& map, const Eigen::Vector2d& hit,
                      const Eigen::Vector2d& free, int k, Eigen::Vector2d* match, double* d2) {
  const CellIndex ih = map.WorldToCell(hit);
  const CellIndex ifree = map.WorldToCell(free);
  const int fdx = ifree.x - ih.x, fdy = ifree.y - ih.y;
  double best = std::numeric_limits<double>::infinity();
  for (int dx = -k; dx <= k; ++dx) {
    for (int dy = -k; dy <= k; ++dy) {
      const CellIndex cell{ih.x + dx, ih.y + dy};
      if (!map.IsOccupied(cell)) continue;
      // Free or unknown before it, as GMapping's fullness test lets unknown
      // cells pass: a wall seen from its far side does not match.
      if (map.At({cell.x + fdx, cell.y + fdy}).log_odds > 0.0f) continue;
      const Eigen::Vector2d m = map.HitPosition(cell);
      const double d = (m - hit).squaredNorm();
      if (d < best) {
        best = d;
        *match = m;
      }
    }
  }
  *d2 = best;
  return best < std::numeric_limits<double>::infinity();
}

}  // namespace

MatchEvaluation ScanMatcher::Evaluate(const grid::OccupancyGrid& map, const PreparedScan& scan,
                                      const Pose2& pose, double score_sigma_m,
                                      size_t stride) const {
  MatchEvaluation e;
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  const int k = options_.kernel_cells;
  const double inv_score_sigma = 1.0 / (2.0 * score_sigma_m * score_sigma_m);
  const double inv_ll_sigma =
      1.0 / (2.0 * options_.likelihood_sigma_m * options_.likelihood_sigma_m);
  const double d_max = (k + 1) * map.resolution_m();
  const double unmatched_ll = -d_max * d_max * inv_ll_sigma;
  for (size_t i = 0; i < scan.size(); i += stride) {
    const Eigen::Vector2d& pe = scan.end_points_robot[i];
    const Eigen::Vector2d& pf = scan.free_points_robot[i];
    const Eigen::Vector2d hit(pose.x + c * pe.x() - s * pe.y(), pose.y + s * pe.x() + c * pe.y());
    const Eigen::Vector2d free(pose.x + c * pf.x() - s * pf.y(), pose.y + s * pf.x() + c * pf.y());
    Eigen::Vector2d match;
    double best;
    if (FindMatch(map, hit, free, k, &match, &best)) {
      e.score += std::exp(-best * inv_score_sigma);
      e.log_likelihood -= std::min(best, d_max * d_max) * inv_ll_sigma;
      ++e.matched;
    } else {
      e.log_likelihood += unmatched_ll;
    }
  }
  return e;
}

Pose2 ScanMatcher::Refine(const grid::OccupancyGrid& map, const PreparedScan& scan,
                          const Pose2& initial, int* evaluations) const {
  // Robust point-to-point ICP against the cells' mean hit positions: each
  // iteration finds every beam's match (the same kernel search as Evaluate)
  // and solves the weighted 2D Procrustes problem in closed form (Umeyama
  // 1991; weights exp(-d^2 / 2 sigma_s^2), i.e. an EM step on the score).
  Pose2 pose = initial;
  const int k = options_.kernel_cells;
  const double inv_sigma = 1.0 / (2.0 * options_.score_sigma_m * options_.score_sigma_m);
  for (int iteration = 0; iteration < 10; ++iteration) {
    const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
    double wsum = 0.0;
    Eigen::Vector2d p_mean = Eigen::Vector2d::Zero(), q_mean = Eigen::Vector2d::Zero();
    std::vector<std::pair<int, Eigen::Vector2d>> pairs;
    std::vector<double> weights;
    pairs.reserve(scan.size());
    weights.reserve(scan.size());
    for (size_t i = 0; i < scan.size(); ++i) {
      const Eigen::Vector2d& pe = scan.end_points_robot[i];
      const Eigen::Vector2d& pf = scan.free_points_robot[i];
      const Eigen::Vector2d hit(pose.x + c * pe.x() - s * pe.y(), pose.y + s * pe.x() + c * pe.y());
      const Eigen::Vector2d free(pose.x + c * pf.x() - s * pf.y(),
                                 pose.y + s * pf.x() + c * pf.y());
      Eigen::Vector2d match;
      double d2;
      if (!FindMatch(map, hit, free, k, &match, &d2)) continue;
      const double w = std::exp(-d2 * inv_sigma);
      pairs.emplace_back(static_cast<int>(i), match);
      weights.push_back(w);
      wsum += w;
      p_mean += w * pe;
      q_mean += w * match;
    }
    ++*evaluations;
    if (pairs.size() < 3 || wsum <= 1e-9) break;
    p_mean /= wsum;
    q_mean /= wsum;
    double sxx = 0, sxy = 0, syx = 0, syy = 0;
    for (size_t j = 0; j < pairs.size(); ++j) {
      const Eigen::Vector2d a = scan.end_points_robot[pairs[j].first] - p_mean;
      const Eigen::Vector2d b = pairs[j].second - q_mean;
      sxx += weights[j] * a.x() * b.x();
      sxy += weights[j] * a.x() * b.y();
      syx += weights[j] * a.y() * b.x();
      syy += weights[j] * a.y() * b.y();
    }
    const double yaw = std::atan2(sxy - syx, sxx + syy);
    const double cy = std::cos(yaw), sy = std::sin(yaw);
    const Pose2 next(q_mean.x() - (cy * p_mean.x() - sy * p_mean.y()),
                     q_mean.y() - (sy * p_mean.x() + cy * p_mean.y()), yaw);
    const double step_m = std::hypot(next.x - pose.x, next.y - pose.y);
    const double step_rad = std::abs(NormalizeAngle(next.yaw - pose.yaw));
    pose = next;
    if (step_m < 1e-4 && step_rad < 1e-5) break;
  }
  return pose;
}

MatchResult ScanMatcher::Optimize(const grid::OccupancyGrid& map, const PreparedScan& scan,
                                  const Pose2& initial) const {
  // Hill climbing with step halving (GMapping's ScanMatcher::optimize): try
  // the six moves +-x, +-y (robot frame), +-yaw; take the best improvement;
  // when none improves, halve the steps, up to 'refinements' times. The
  // score's sigma is annealed with the step (sigma = max(sigma_s, step)), so
  // the first, coarse steps see a wide basin and the last ones the sharp
  // optimum (graduated non-convexity, Blake & Zisserman 1987).
  MatchResult r;
  r.pose = initial;
  // Odometry can be off by tenths of a radian between updates (the raw MIT
  // CSAIL odometry: 0.066 rad RMS per scan, 102 of 1988 scans off by more
  // than 0.15 rad, measured against GMapping's corrected poses), far outside
  // a hill climber's basin. So first sweep the heading over
  // +-yaw_search_rad on a subset of the beams with a wide score sigma, the
  // way a correlative matcher searches rotations (Olson 2009), and start
  // from the best heading.
  const size_t coarse_stride = static_cast<size_t>(std::max(1, options_.coarse_beam_step));
  if (options_.yaw_search_rad > 0.0) {
    const int n =
        static_cast<int>(std::ceil(options_.yaw_search_rad / options_.yaw_search_step_rad));
    double best_score = -1.0;
    Pose2 best_pose = initial;
    for (int k = -n; k <= n; ++k) {
      const Pose2 q(initial.x, initial.y, initial.yaw + k * options_.yaw_search_step_rad);
      const MatchEvaluation e = Evaluate(map, scan, q, options_.linear_step_m, coarse_stride);
      ++r.evaluations;
      // Ties go to the smallest correction (k visited from -n; prefer |k| small).
      if (e.score > best_score + 1e-9 ||
          (std::abs(e.score - best_score) <= 1e-9 &&
           std::abs(k) <
               std::abs(static_cast<int>(std::lround(NormalizeAngle(best_pose.yaw - initial.yaw) /
                                                     options_.yaw_search_step_rad))))) {
        best_score = e.score;
        best_pose = q;
      }
    }
    r.pose = best_pose;
  }
  double lin = options_.linear_step_m, ang = options_.angular_step_rad;
  double sigma = std::max(options_.score_sigma_m, lin);
  r.evaluation = Evaluate(map, scan, r.pose, sigma, coarse_stride);
  ++r.evaluations;
  int refinement = 0;
  while (refinement <= options_.refinements && r.evaluations < options_.max_evaluations) {
    Pose2 best_pose = r.pose;
    MatchEvaluation best = r.evaluation;
    const double c = std::cos(r.pose.yaw), s = std::sin(r.pose.yaw);
    const Pose2 moves[6] = {
        {r.pose.x + c * lin, r.pose.y + s * lin, r.pose.yaw},
        {r.pose.x - c * lin, r.pose.y - s * lin, r.pose.yaw},
        {r.pose.x - s * lin, r.pose.y + c * lin, r.pose.yaw},
        {r.pose.x + s * lin, r.pose.y - c * lin, r.pose.yaw},
        {r.pose.x, r.pose.y, r.pose.yaw + ang},
        {r.pose.x, r.pose.y, r.pose.yaw - ang},
    };
    for (const Pose2& m : moves) {
      const MatchEvaluation e = Evaluate(map, scan, m, sigma, coarse_stride);
      ++r.evaluations;
      if (e.score > best.score) {
        best = e;
        best_pose = m;
      }
    }
    if (best.score > r.evaluation.score) {
      r.pose = best_pose;
      r.evaluation = best;
    } else {
      ++refinement;
      lin *= 0.5;
      ang *= 0.5;
      const double next_sigma = std::max(options_.score_sigma_m, lin);
      if (next_sigma != sigma) {
        sigma = next_sigma;
        r.evaluation = Evaluate(map, scan, r.pose, sigma, coarse_stride);
        ++r.evaluations;
      }
    }
  }
  r.evaluation = Evaluate(map, scan, r.pose);
  ++r.evaluations;
  const Pose2 refined = Refine(map, scan, r.pose, &r.evaluations);
  const MatchEvaluation refined_eval = Evaluate(map, scan, refined);
  ++r.evaluations;
  if (refined_eval.score >= r.evaluation.score) {
    r.pose = refined;
    r.evaluation = refined_eval;
  }
  r.success = scan.size() > 0 && r.evaluation.matched >= options_.min_matched_fraction *
                                                             static_cast<double>(scan.size());
  return r;
}

}  // namespace sightline::rbpf
