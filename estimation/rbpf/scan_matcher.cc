#include "estimation/rbpf/scan_matcher.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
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
  if (!(wide_search_m >= 0) ||
      (wide_search_m > 0 &&
       (!(wide_search_step_m > 0) || !(wide_search_rad >= 0) || !(wide_search_yaw_step_rad > 0) ||
        wide_search_beam_step < 1 || wide_search_m / wide_search_step_m > 50))) {
    return fail("wide search: range >= 0, step > 0, at most 50 steps, beam step >= 1");
  }
  if (!(wide_search_trigger >= 0 && wide_search_trigger <= 1)) {
    return fail("wide_search_trigger must be in [0, 1]");
  }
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
  std::vector<size_t> beam;  // beam index of each end point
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
    beam.push_back(i);
  }
  // Normals by principal components of the end points of the neighbouring
  // beams (+-2 beams, all within 4 cells of the point); accepted where the
  // points lie on a line (smallest eigenvalue < 1% of the largest).
  const size_t n = out.end_points_robot.size();
  out.normals_robot.assign(n, Eigen::Vector2d::Zero());
  const double max_gap2 = std::pow(4.0 * resolution_m, 2);
  for (size_t j = 0; j < n; ++j) {
    const Eigen::Vector2d& c = out.end_points_robot[j];
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    std::vector<Eigen::Vector2d> pts;
    for (size_t q = j >= 2 ? j - 2 : 0; q < std::min(n, j + 3); ++q) {
      if (beam[q] + 2 * options_.beam_step < beam[j] || beam[q] > beam[j] + 2 * options_.beam_step)
        continue;
      if ((out.end_points_robot[q] - c).squaredNorm() > max_gap2) continue;
      pts.push_back(out.end_points_robot[q]);
      mean += out.end_points_robot[q];
    }
    if (pts.size() < 3) continue;
    mean /= static_cast<double>(pts.size());
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (const auto& p : pts) cov += (p - mean) * (p - mean).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
    if (eig.eigenvalues()(0) > 0.01 * eig.eigenvalues()(1)) continue;
    out.normals_robot[j] = eig.eigenvectors().col(0).normalized();
  }
  return out;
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
  // Fast path (~85% of the calls): the kernel and its free cells lie in one
  // tile, read directly from it. Same arithmetic as the general path below.
  const int r = k + std::max(std::abs(fdx), std::abs(fdy));
  bool one_tile = false;
  const grid::Cell* cells = map.TileCells({ih.x - r, ih.y - r}, {ih.x + r, ih.y + r}, &one_tile);
  if (one_tile) {
    if (cells == nullptr) {
      *d2 = best;
      return false;
    }
    const float occupied = map.occupied_log_odds();
    const double res = map.resolution_m();
    for (int dx = -k; dx <= k; ++dx) {
      for (int dy = -k; dy <= k; ++dy) {
        const CellIndex cell{ih.x + dx, ih.y + dy};
        const grid::Cell& c = cells[grid::OccupancyGrid::LocalIndex(cell)];
        if (!(c.log_odds > occupied)) continue;
        if (cells[grid::OccupancyGrid::LocalIndex({cell.x + fdx, cell.y + fdy})].log_odds > 0.0f)
          continue;
        const Eigen::Vector2d m =
            res * Eigen::Vector2d(cell.x + c.hit_mean_x, cell.y + c.hit_mean_y);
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

namespace {

// Pruning thresholds sit this far below the best score so far: a pruned pose
// scores less than the best by more than any rounding of the sums.
constexpr double kPruneMargin = 1e-6;

// Score (sum of exp kernels) and/or log-likelihood of the scan at 'pose';
// the exp is skipped when the score is not wanted (the proposal's 27
// evaluations per particle need only the likelihood).
template <bool kScore, bool kLikelihood>
MatchEvaluation EvaluateBeams(const grid::OccupancyGrid& map, const PreparedScan& scan,
                              const Pose2& pose, int k, double score_sigma_m,
                              double likelihood_sigma_m, size_t stride,
                              double prune_below = -std::numeric_limits<double>::infinity()) {
  MatchEvaluation e;
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  const double inv_score_sigma = 1.0 / (2.0 * score_sigma_m * score_sigma_m);
  const double inv_ll_sigma = 1.0 / (2.0 * likelihood_sigma_m * likelihood_sigma_m);
  const double d_max = (k + 1) * map.resolution_m();
  const double unmatched_ll = -d_max * d_max * inv_ll_sigma;
  // Beams still to evaluate, each adding at most exp(0) = 1 to the score.
  double remaining = static_cast<double>((scan.size() + stride - 1) / stride);
  for (size_t i = 0; i < scan.size(); i += stride) {
    if (kScore && !kLikelihood && e.score + remaining < prune_below) {
      e.pruned = true;
      return e;
    }
    remaining -= 1.0;
    const Eigen::Vector2d& pe = scan.end_points_robot[i];
    const Eigen::Vector2d& pf = scan.free_points_robot[i];
    const Eigen::Vector2d hit(pose.x + c * pe.x() - s * pe.y(), pose.y + s * pe.x() + c * pe.y());
    const Eigen::Vector2d free(pose.x + c * pf.x() - s * pf.y(), pose.y + s * pf.x() + c * pf.y());
    Eigen::Vector2d match;
    double best;
    if (FindMatch(map, hit, free, k, &match, &best)) {
      if (kScore) e.score += std::exp(-best * inv_score_sigma);
      if (kLikelihood) e.log_likelihood -= std::min(best, d_max * d_max) * inv_ll_sigma;
      ++e.matched;
    } else if (kLikelihood) {
      e.log_likelihood += unmatched_ll;
    }
  }
  return e;
}

}  // namespace

MatchEvaluation ScanMatcher::Evaluate(const grid::OccupancyGrid& map, const PreparedScan& scan,
                                      const Pose2& pose) const {
  return EvaluateBeams<true, true>(map, scan, pose, options_.kernel_cells, options_.score_sigma_m,
                                   options_.likelihood_sigma_m, 1);
}

double ScanMatcher::LogLikelihood(const grid::OccupancyGrid& map, const PreparedScan& scan,
                                  const Pose2& pose) const {
  return EvaluateBeams<false, true>(map, scan, pose, options_.kernel_cells, options_.score_sigma_m,
                                    options_.likelihood_sigma_m, 1)
      .log_likelihood;
}

MatchEvaluation ScanMatcher::Score(const grid::OccupancyGrid& map, const PreparedScan& scan,
                                   const Pose2& pose, double score_sigma_m, size_t stride,
                                   double prune_below) const {
  return EvaluateBeams<true, false>(map, scan, pose, options_.kernel_cells, score_sigma_m,
                                    options_.likelihood_sigma_m, stride, prune_below);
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

void ScanMatcher::HillClimb(const grid::OccupancyGrid& map, const PreparedScan& scan,
                            size_t coarse_stride, int max_evaluations, MatchResult* result) const {
  MatchResult& r = *result;
  const int budget_end = max_evaluations;
  double lin = options_.linear_step_m, ang = options_.angular_step_rad;
  double sigma = std::max(options_.score_sigma_m, lin);
  r.evaluation = Score(map, scan, r.pose, sigma, coarse_stride);
  ++r.evaluations;
  int refinement = 0;
  while (refinement <= options_.refinements && r.evaluations < budget_end) {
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
      const MatchEvaluation e =
          Score(map, scan, m, sigma, coarse_stride, best.score - kPruneMargin);
      ++r.evaluations;
      if (!e.pruned && e.score > best.score) {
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
        r.evaluation = Score(map, scan, r.pose, sigma, coarse_stride);
        ++r.evaluations;
      }
    }
  }
}

MatchResult ScanMatcher::Optimize(const grid::OccupancyGrid& map, const PreparedScan& scan,
                                  const Pose2& initial, bool icp_refine,
                                  const Eigen::Matrix3d* prior_information) const {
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
      const MatchEvaluation e =
          Score(map, scan, q, options_.linear_step_m, coarse_stride, best_score - kPruneMargin);
      ++r.evaluations;
      // Ties go to the smallest correction (k visited from -n; prefer |k| small).
      if (!e.pruned && (e.score > best_score + 1e-9 ||
                        (std::abs(e.score - best_score) <= 1e-9 &&
                         std::abs(k) < std::abs(static_cast<int>(
                                           std::lround(NormalizeAngle(best_pose.yaw - initial.yaw) /
                                                       options_.yaw_search_step_rad)))))) {
        best_score = e.score;
        best_pose = q;
      }
    }
    r.pose = best_pose;
  }
  HillClimb(map, scan, coarse_stride, options_.max_evaluations, &r);
  r.evaluation = Evaluate(map, scan, r.pose);
  ++r.evaluations;
  // Re-localization when the local search did not lock on: the odometry can
  // be off by decimetres (the raw MIT CSAIL log stalls for a second and then
  // jumps), beyond the hill climber's basin. A correlative search (Olson
  // 2009) over +-wide_search_m and +-wide_search_rad on a coarse beam subset
  // with a wide score kernel, then the same hill climbing from its best pose.
  // The result replaces the local one only if it is more probable: higher
  // log p(z | m, x) + log p(x | prediction) with the motion model's
  // information (without one, a higher score). In a self-similar corridor
  // the wide search finds shifted poses that fit as well, and the prior
  // keeps the local one; after an odometry glitch hundreds of beams match
  // that did not, which outweighs the prior by far.
  // The trigger counts only beams whose end point falls in a cell the map
  // knows: in new territory most beams end in unknown space, which is no
  // sign of a bad pose.
  auto known_end_points = [&](const Pose2& x) {
    int known = 0;
    for (size_t i = 0; i < scan.size(); ++i) {
      if (map.IsKnown(map.WorldToCell(x * scan.end_points_robot[i]))) ++known;
    }
    return known;
  };
  if (options_.wide_search_m > 0.0 &&
      r.evaluation.matched < options_.wide_search_trigger * static_cast<double>(scan.size()) &&
      r.evaluation.matched < options_.wide_search_trigger * known_end_points(r.pose)) {
    const size_t stride = static_cast<size_t>(std::max(1, options_.wide_search_beam_step));
    const double step_m = options_.wide_search_step_m;
    const int nxy = static_cast<int>(std::ceil(options_.wide_search_m / step_m));
    const int nyaw =
        static_cast<int>(std::ceil(options_.wide_search_rad / options_.wide_search_yaw_step_rad));
    double best_score = -1.0;
    Pose2 best_pose = initial;
    // The grid's maximum is at least the score of any of its poses: the ones
    // at the prediction and nearest the local result bound the pruning from
    // the start (an exact bound: the pick is the same as without pruning).
    auto grid_pose = [&](int ia, int ix, int iy) {
      return Pose2(initial.x + ix * step_m, initial.y + iy * step_m,
                   initial.yaw + ia * options_.wide_search_yaw_step_rad);
    };
    auto clamp_index = [](double v, int n) {
      return std::max(-n, std::min(n, static_cast<int>(std::lround(v))));
    };
    const double seed_score =
        std::max(Score(map, scan, grid_pose(0, 0, 0), step_m, stride).score,
                 Score(map, scan,
                       grid_pose(clamp_index(NormalizeAngle(r.pose.yaw - initial.yaw) /
                                                 options_.wide_search_yaw_step_rad,
                                             nyaw),
                                 clamp_index((r.pose.x - initial.x) / step_m, nxy),
                                 clamp_index((r.pose.y - initial.y) / step_m, nxy)),
                       step_m, stride)
                     .score);
    r.evaluations += 2;
    for (int ia = -nyaw; ia <= nyaw; ++ia) {
      const double yaw = initial.yaw + ia * options_.wide_search_yaw_step_rad;
      for (int ix = -nxy; ix <= nxy; ++ix) {
        for (int iy = -nxy; iy <= nxy; ++iy) {
          const Pose2 q(initial.x + ix * step_m, initial.y + iy * step_m, yaw);
          const MatchEvaluation e =
              Score(map, scan, q, step_m, stride, std::max(best_score, seed_score) - kPruneMargin);
          ++r.evaluations;
          if (!e.pruned && e.score > best_score) {
            best_score = e.score;
            best_pose = q;
          }
        }
      }
    }
    MatchResult wide;
    wide.pose = best_pose;
    HillClimb(map, scan, coarse_stride, options_.max_evaluations, &wide);
    r.evaluations += wide.evaluations;
    wide.evaluation = Evaluate(map, scan, wide.pose);
    ++r.evaluations;
    auto log_prior = [&](const Pose2& x) {
      if (prior_information == nullptr) return 0.0;
      const Eigen::Vector3d d(x.x - initial.x, x.y - initial.y,
                              NormalizeAngle(x.yaw - initial.yaw));
      return -0.5 * d.dot(*prior_information * d);
    };
    const bool better = prior_information != nullptr
                            ? wide.evaluation.log_likelihood + log_prior(wide.pose) >
                                  r.evaluation.log_likelihood + log_prior(r.pose)
                            : wide.evaluation.score > r.evaluation.score;
    if (better) {
      r.pose = wide.pose;
      r.evaluation = wide.evaluation;
      r.relocalized = true;
    }
  }
  if (icp_refine) {
    const Pose2 refined = Refine(map, scan, r.pose, &r.evaluations);
    const MatchEvaluation refined_eval = Evaluate(map, scan, refined);
    ++r.evaluations;
    if (refined_eval.score >= r.evaluation.score) {
      r.pose = refined;
      r.evaluation = refined_eval;
    }
  }
  r.success = scan.size() > 0 && r.evaluation.matched >= options_.min_matched_fraction *
                                                             static_cast<double>(scan.size());
  return r;
}

MapEstimate ScanMatcher::MapRefine(const grid::OccupancyGrid& map, const PreparedScan& scan,
                                   const Pose2& initial, const Pose2& prior_mean,
                                   const Eigen::Matrix3d& prior_information,
                                   double information_scale) const {
  MapEstimate out;
  out.pose = initial;
  const int k = options_.kernel_cells;
  const double inv_var =
      information_scale / (options_.likelihood_sigma_m * options_.likelihood_sigma_m);
  // Robust weights: the score's Gaussian kernel (an EM step on the score, as
  // in Refine), so beams that match far away count little.
  const double inv_kernel = 1.0 / (2.0 * options_.score_sigma_m * options_.score_sigma_m);
  Eigen::Matrix3d h_scan = Eigen::Matrix3d::Zero();
  for (int iteration = 0; iteration < 12; ++iteration) {
    const Pose2& x = out.pose;
    const double c = std::cos(x.yaw), s = std::sin(x.yaw);
    Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    int matched = 0;
    for (size_t i = 0; i < scan.size(); ++i) {
      const Eigen::Vector2d& pe = scan.end_points_robot[i];
      const Eigen::Vector2d& pf = scan.free_points_robot[i];
      const Eigen::Vector2d hit(x.x + c * pe.x() - s * pe.y(), x.y + s * pe.x() + c * pe.y());
      const Eigen::Vector2d free(x.x + c * pf.x() - s * pf.y(), x.y + s * pf.x() + c * pf.y());
      Eigen::Vector2d match = Eigen::Vector2d::Zero();
      double d2 = 0.0;
      if (!FindMatch(map, hit, free, k, &match, &d2)) continue;
      ++matched;
      const double w = std::exp(-d2 * inv_kernel) * inv_var;
      // d hit / d (x, y, yaw)
      Eigen::Matrix<double, 2, 3> j;
      j << 1.0, 0.0, -s * pe.x() - c * pe.y(),  //
          0.0, 1.0, c * pe.x() - s * pe.y();
      const Eigen::Vector2d e = hit - match;
      const Eigen::Vector2d& nr = scan.normals_robot[i];
      if (nr.squaredNorm() > 0.5) {
        const Eigen::Vector2d nm(c * nr.x() - s * nr.y(), s * nr.x() + c * nr.y());
        const Eigen::RowVector3d jl = nm.transpose() * j;
        h += w * jl.transpose() * jl;
        g += w * jl.transpose() * nm.dot(e);
      } else {
        h += w * j.transpose() * j;
        g += w * j.transpose() * e;
      }
    }
    Eigen::Vector3d ep(x.x - prior_mean.x, x.y - prior_mean.y,
                       NormalizeAngle(x.yaw - prior_mean.yaw));
    const Eigen::Matrix3d a = h + prior_information;
    const Eigen::Vector3d b = g + prior_information * ep;
    out.matched = matched;
    h_scan = h;
    ++out.iterations;
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(a);
    if (ldlt.info() != Eigen::Success) break;
    const Eigen::Vector3d step = -ldlt.solve(b);
    if (!step.allFinite()) break;
    out.pose = Pose2(x.x + step.x(), x.y + step.y(), x.yaw + step.z());
    if (std::hypot(step.x(), step.y()) < 1e-4 && std::abs(step.z()) < 1e-5) break;
  }
  out.information = h_scan + prior_information;
  return out;
}

}  // namespace sightline::rbpf
