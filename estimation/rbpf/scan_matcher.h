// Scan matching of a laser scan against a particle's own occupancy grid, for
// the improved proposal of the RBPF (Grisetti, Stachniss, Burgard 2007,
// "Improved techniques for grid mapping with Rao-Blackwellized particle
// filters", IEEE T-RO 23(1), Sec. IV).
//
// Why this matcher: the map is different for every particle and changes at
// every update, so anything precomputed per map (a likelihood field / distance
// transform, a multi-resolution pyramid as in Olson 2009 or Cartographer)
// would have to be rebuilt 30x per update. Instead, as GMapping does, each
// beam end point looks for the nearest occupied cell within a small kernel
// (+-1 cell) whose cell one step back along the beam is not occupied (free
// or unknown, so a wall seen from its other side does not match), and distances are measured to
// that cell's mean hit position (sub-cell accurate). The score
//   s(x) = sum_beams exp(-d^2 / (2 sigma_s^2))
// is maximized by hill climbing from the odometry prediction with
// step-halving (GMapping's ScanMatcher::optimize), and the per-beam
// log-likelihood
//   log p(z | m, x) = sum_beams -min(d, d_max)^2 / (2 sigma_l^2)
// (d_max = (kernel_cells + 1) cells for beams without a match) drives the
// proposal and the weights. GMapping uses exp(-d^2 / 0.05) with d in metres,
// nearly flat over its +-1 cell kernel, so its score mostly counts matched
// beams and localizes to about a cell; a sigma of a fraction of a cell makes
// the optimum sharp at the sub-cell hit means. The hill climber's result is
// then refined by robust point-to-point ICP against the matched hit means
// (closed-form 2D Procrustes per iteration), which converges to the sub-cell
// optimum in a few evaluations where step-halving would need dozens. Cost
// per evaluation: beams x kernel cells.
#ifndef SIGHTLINE_ESTIMATION_RBPF_SCAN_MATCHER_H_
#define SIGHTLINE_ESTIMATION_RBPF_SCAN_MATCHER_H_

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "estimation/geometry/pose2.h"
#include "estimation/grid/occupancy_grid.h"
#include "frontends/sensors/sensor_data.h"

namespace sightline::rbpf {

struct ScanMatcherOptions {
  int kernel_cells = 1;              // search radius around each end point
  double score_sigma_m = 0.02;       // sigma_s
  double likelihood_sigma_m = 0.03;  // sigma_l
  double max_range_m = 20.0;         // beams longer than this are not matched
  int beam_step = 1;                 // use every beam_step-th beam
  double linear_step_m = 0.05;       // initial hill-climbing steps (GMapping lstep/astep)
  double angular_step_rad = 0.05;
  int refinements = 5;        // step halvings (GMapping "iterations")
  int max_evaluations = 120;  // evaluations per optimization, heading sweep included
  // Heading sweep before hill climbing (see Optimize), and the beam subset
  // (every coarse_beam_step-th beam) the sweep and the hill climbing use;
  // the final ICP refinement and the likelihood use every beam.
  double yaw_search_rad = 0.35;
  double yaw_search_step_rad = 0.025;
  int coarse_beam_step = 3;
  // Wide correlative search (see Optimize) when fewer than wide_search_trigger
  // of the beams, and of the beams ending in known cells, matched after the
  // local search; wide_search_m = 0 disables.
  double wide_search_m = 0.4;
  double wide_search_rad = 0.35;
  double wide_search_step_m = 0.05;         // the score kernel's sigma too
  double wide_search_yaw_step_rad = 0.025;  // the hill climbing refines both
  int wide_search_beam_step = 6;
  double wide_search_trigger = 0.5;
  // A match counts as successful when this fraction of the used beams
  // matched a map cell; otherwise the filter falls back to odometry.
  double min_matched_fraction = 0.3;

  bool IsValid(std::string* why) const;
};

// A scan reduced to what matching needs: end points and "one cell before"
// points in the robot frame, for the beams that returned within max_range_m.
struct PreparedScan {
  std::vector<Eigen::Vector2d> end_points_robot;
  std::vector<Eigen::Vector2d> free_points_robot;
  // Unit normal of the surface at each end point (robot frame), estimated
  // from the neighbouring end points of the same scan; zero where the
  // neighbourhood is not line-like (corners, clutter, isolated returns).
  std::vector<Eigen::Vector2d> normals_robot;
  size_t size() const { return end_points_robot.size(); }
};

struct MatchEvaluation {
  double score = 0.0;
  double log_likelihood = 0.0;
  int matched = 0;
  // The evaluation stopped early because the score could no longer reach
  // the caller's threshold (ScanMatcher::Score); score and matched are partial.
  bool pruned = false;
};

// The maximum a posteriori pose of a scan given a Gaussian prior (the motion
// model's prediction), and the Laplace approximation of the posterior around
// it: information = H_scan + prior_information.
struct MapEstimate {
  Pose2 pose;
  Eigen::Matrix3d information = Eigen::Matrix3d::Zero();
  int matched = 0;
  int iterations = 0;
};

struct MatchResult {
  Pose2 pose;
  MatchEvaluation evaluation;
  int evaluations = 0;
  bool success = false;
  bool relocalized = false;  // the wide search replaced the local result
};

class ScanMatcher {
 public:
  explicit ScanMatcher(const ScanMatcherOptions& options) : options_(options) {}
  const ScanMatcherOptions& options() const { return options_; }

  PreparedScan Prepare(const LaserScan& scan, double resolution_m) const;
  MatchEvaluation Evaluate(const grid::OccupancyGrid& map, const PreparedScan& scan,
                           const Pose2& pose_map_robot) const;
  // Evaluate(...).log_likelihood without computing the score.
  double LogLikelihood(const grid::OccupancyGrid& map, const PreparedScan& scan,
                       const Pose2& pose_map_robot) const;
  // Heading sweep + annealed hill climbing; with 'icp_refine' also the
  // point-to-point ICP polish.
  // 'prior_information' (optional): information matrix of the prediction
  // 'initial_pose_map_robot' (the motion model's), used to decide whether a
  // wide-search result beats the local one (see Optimize).
  MatchResult Optimize(const grid::OccupancyGrid& map, const PreparedScan& scan,
                       const Pose2& initial_pose_map_robot, bool icp_refine = true,
                       const Eigen::Matrix3d* prior_information = nullptr) const;
  // Gauss-Newton on the robust point-to-line residuals (point-to-point where
  // a beam has no normal) of the scan against the map, plus the prior
  //   (x - prior_mean)^T prior_information (x - prior_mean),
  // from 'initial' with correspondences re-found at every iteration (ICP
  // with a prior; point-to-line as in Chen & Medioni 1992, Censi 2008). The
  // scan's information counts each residual with variance
  // likelihood_sigma_m^2 / information_scale, because neighbouring beams are
  // far from independent. Along a featureless corridor the scan carries no
  // information and the prior (the odometry) decides, which a matcher
  // without prior cannot do: it slides.
  MapEstimate MapRefine(const grid::OccupancyGrid& map, const PreparedScan& scan,
                        const Pose2& initial, const Pose2& prior_mean,
                        const Eigen::Matrix3d& prior_information, double information_scale) const;

 private:
  // Score and matched beams only (log_likelihood stays 0), with the score
  // kernel 'score_sigma_m', on every 'stride'-th beam: the searches' objective.
  // Stops (pruned) as soon as the score is sure to end below 'prune_below':
  // each remaining beam adds at most 1. The searches pass their best score
  // so far, so pruning never changes which pose they pick.
  MatchEvaluation Score(const grid::OccupancyGrid& map, const PreparedScan& scan,
                        const Pose2& pose_map_robot, double score_sigma_m, size_t stride,
                        double prune_below = -std::numeric_limits<double>::infinity()) const;
  // Annealed hill climbing from result->pose while result->evaluations <
  // max_evaluations.
  void HillClimb(const grid::OccupancyGrid& map, const PreparedScan& scan, size_t coarse_stride,
                 int max_evaluations, MatchResult* result) const;
  Pose2 Refine(const grid::OccupancyGrid& map, const PreparedScan& scan, const Pose2& initial,
               int* evaluations) const;
  ScanMatcherOptions options_;
};

}  // namespace sightline::rbpf

#endif  // SIGHTLINE_ESTIMATION_RBPF_SCAN_MATCHER_H_
