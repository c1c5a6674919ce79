// Rao-Blackwellized particle filter for occupancy-grid SLAM (Murphy 1999;
// Grisetti, Stachniss, Burgard 2007, "Improved techniques for grid mapping
// with Rao-Blackwellized particle filters"; Stachniss et al. 2005, Sec. III).
//
// Each particle is a trajectory hypothesis with its own map. An update
// (triggered when the odometry moved linear_update_m or angular_update_rad):
//  1. per particle, in parallel: predict with odometry, scan-match against the
//     particle's own map, and if the match succeeded draw the new pose from
//     the improved proposal N(mu, Sigma), fitted to K poses x_j around the
//     optimum with tau_j = p(z | m, x_j) p(x_j | x_{t-1}, u); the weight
//     grows by the normalizer eta = sum_j tau_j (Grisetti 2007, Eq. 9-20).
//     If the match failed, sample the motion model and weight by p(z|m,x).
//  2. selective resampling (Grisetti 2007, Sec. V): when
//     N_eff = 1 / sum w_i^2 < resample_threshold * N, low-variance
//     resampling (Thrun et al. 2005, Table 4.4). Resampled particles share
//     map tiles and trajectory nodes with their parent (copy-on-write).
//  3. per particle, in parallel: integrate the scan into its map.
// Every random draw of particle i at update t comes from a generator forked
// from (seed, t, i), so the result is identical for any thread count.
//
// Weights: the beams of one scan are far from independent, so the raw scan
// likelihood makes weights degenerate; as GMapping does (its "ogain"), the
// normalized weights are exp(gain * (log w - max log w)) with
// gain = 1 / (observation_gain * N).
//
// Entropy (Stachniss et al. 2005, Sec. IV): Eq. 11,
//   H(x_1:t, m) ~= H(x_1:t) + sum_i w_i H(m_i),
// with the map entropy of Eq. 12 (area-weighted, estimation/grid) and the
// trajectory entropy of Eq. 13: the entropy of a Gaussian fitted to the
// particles' poses at each update, averaged first over the updates made at
// the same place (a cell of place_cell_m) and then over places, to reduce the
// dependency between entropies when the robot returns to a place (the
// paper's remark below Eq. 14).
#ifndef SIGHTLINE_ESTIMATION_RBPF_RBPF_H_
#define SIGHTLINE_ESTIMATION_RBPF_RBPF_H_

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "estimation/belief/belief.h"
#include "estimation/geometry/random.h"
#include "estimation/grid/occupancy_grid.h"
#include "estimation/rbpf/motion_model.h"
#include "estimation/rbpf/scan_matcher.h"
#include "frontends/sensors/sensor_data.h"

namespace sightline::rbpf {

struct RbpfOptions {
  int num_particles = 30;
  grid::GridOptions grid;
  ScanMatcherOptions matcher;
  // Odometry noise of the motion model (Probabilistic Robotics Table 5.6),
  // applied to the whole increment between two updates.
  std::array<double, 4> motion_alphas{0.01, 0.0025, 0.01, 0.0025};
  double linear_update_m = 0.5;
  double angular_update_rad = 0.25;
  double resample_threshold = 0.5;  // fraction of num_particles
  // Improved proposal: the K = (2 * proposal_steps + 1)^3 poses x_j lie on a
  // grid of +-proposal_linear_range_m (x, y) and +-proposal_angular_range_rad.
  double proposal_linear_range_m = 0.02;
  double proposal_angular_range_rad = 0.01;
  int proposal_steps = 1;
  // kLaplace: the proposal is the Laplace approximation of
  // p(z | m, x) p(x | x', u) at its maximum (found by ScanMatcher::MapRefine
  // with the motion prediction as prior), N(x*, (H_scan + Sigma_u^-1)^-1), and
  // the weight grows by the normalizer of that Gaussian,
  //   log eta = log p(z | m, x*) + log N(x*; x_pred, Sigma_u) + 0.5 log |2 pi Sigma|
  // (the same integral Grisetti 2007 Eq. 16-18 approximates with K samples).
  // It keeps the motion model's spread along directions the scan cannot see
  // (a corridor), where K samples within +-2 cm cannot. kSampled: Grisetti's
  // K-sample fit on the grid above.
  enum class Proposal { kLaplace, kSampled };
  Proposal proposal = Proposal::kSampled;
  // Scan information per residual: information_scale / likelihood_sigma^2.
  double proposal_information_scale = 0.1;
  double observation_gain = 3.0;  // GMapping's ogain
  double place_cell_m = 1.0;      // trajectory entropy: size of a "place"
  // Predicted observations (IntegratePredictedObservations, Stachniss et al.
  // 2005 Sec. V). kWeights (default): each particle is re-localized in its
  // own map through its trajectory (the pose its own trajectory node gives
  // the place the predicted scan sees) and weighted by how far that lies
  // from its motion prediction, then selectively resampled (details at
  // PredictWithWeights in rbpf.cc): the trajectory entropy falls where the
  // particles disagree about places mapped long ago (loop closing), not
  // where they retrace mapped ground. Known cells are not re-integrated
  // (their entropy change is second order); the beams that reach unknown
  // cells count the unknown area they cover, valued at the learned average
  // information per unknown area (the paper's statistics of the entropy
  // change per unknown cell). kFullUpdate: every predicted scan goes through
  // AddScan (scan matching, proposal, map update): ~50x slower.
  enum class Prediction { kWeights, kFullUpdate };
  Prediction prediction = Prediction::kWeights;
  int prediction_beam_step = 3;          // beams of a predicted scan that are cast
  double prediction_update_m = 1.0;      // predicted updates along a path (>= linear_update_m)
  double unknown_coverage_cell_m = 0.2;  // cell of the unknown-area count
  // Predicted beams count an unknown cell at depth d into unknown space with
  // exp(-d / UnknownFreePathM()), the mean depth real beams got there;
  // false: every cell up to the range counts fully.
  bool attenuate_unknown_beams = true;
  int threads = 0;  // <= 0: all cores

  bool IsValid(std::string* why) const;
};

// Where real scans failed to observe unknown space that predicted beams
// reach: per coarse cell (RbpfOptions::unknown_coverage_cell_m), how many
// real updates were predicted to cover it and left it unknown. Predicted
// beams weigh such a cell by 1 / (1 + misses): space next to mapped corridors that
// stays unknown (beyond the laser's returns, behind unmapped clutter, too
// thin to hit) is not worth a trip as much as a frontier nobody looked at
// yet. Without it, place revisits through mapped corridors were predicted
// 12x the map information they brought (hospital, infogain, seed 1).
struct UnobservedMemory {
  double cell_m = 0.2;
  std::unordered_map<int64_t, uint16_t> misses;
  int64_t Key(const Eigen::Vector2d& p) const;
  double Weight(const Eigen::Vector2d& p) const;  // 1 / (1 + misses)
  void AddMiss(const Eigen::Vector2d& p);
};

// One pose of one particle's trajectory; particles share their common past.
struct TrajectoryNode {
  Pose2 pose;
  double time_s = 0.0;
  int update = 0;  // index of the filter update that made it
  std::shared_ptr<const TrajectoryNode> parent;
};

// Weighted first and second moments of poses, each taken as its offset from
// a reference pose (yaw relative to the reference's, so particles on both
// sides of +-pi average correctly). Weights are normalized by the caller.
class PoseMoments {
 public:
  void Add(const Pose2& pose, const Pose2& reference, double weight);
  // The weighted mean offset and the covariance about it.
  const Eigen::Vector3d& MeanOffset() const { return sum_; }
  Eigen::Matrix3d Covariance() const;

 private:
  Eigen::Vector3d sum_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d sum2_ = Eigen::Matrix3d::Zero();
};

struct Particle {
  Pose2 pose;
  double log_weight = 0.0;        // since the last resampling
  double total_log_weight = 0.0;  // whole history (picks the best particle)
  grid::OccupancyGrid map;
  std::shared_ptr<const TrajectoryNode> node;
  explicit Particle(const grid::GridOptions& o) : map(o) {}
};

struct UpdateReport {
  bool updated = false;
  bool resampled = false;
  double neff = 0.0;
  int matched_particles = 0;  // scan match succeeded
};

class RbpfMapper : public Belief {
 public:
  // Throws InputError for invalid options.
  RbpfMapper(const RbpfOptions& options, uint64_t seed);

  // Feeds one scan (its pose_odom_robot is the odometry). The first scan
  // initializes the filter at that odometry pose; later ones update it once
  // the robot moved enough. Throws InputError for a scan with non-finite
  // poses or ranges.
  UpdateReport AddScan(const LaserScan& scan);
  // An absolute measurement of the robot's pose in the map frame from
  // another sensor (a mapped camera of the network seeing the robot's
  // target): z = truth + n, n ~ N(0, covariance) over the additive
  // (dx, dy, dyaw), taken when the odometry read 'odometry'. Kept until the
  // next update, moved there by the odometry (its covariance grows by the
  // motion model's), and multiplied into every particle's proposal prior:
  // the Laplace proposal then samples from
  //   p(z_scan | m, x) p(x | x', u) p(z_fix | x)
  // and the weight grows by its normalizer, so particles that agree with the
  // fix gain weight and the fix corrects the pose where the scan cannot see
  // (along a corridor). The standard way a particle filter takes an
  // absolute measurement (Thrun et al. 2005, Sec. 4.3; GPS in RBPF SLAM,
  // e.g. Montemerlo et al. 2002 for landmarks). Ignored before the first
  // scan. Fixes from one 'source' between two updates (a camera watching the
  // robot drive by) share that source's error: they are averaged, with their
  // average covariance, not fused as independent; fixes from different
  // sources are. Throws InputError for a non-finite z or odometry, or a
  // covariance that is not symmetric positive definite.
  void AddPoseFix(const Pose2& z_map_robot, const Eigen::Matrix3d& covariance,
                  const Pose2& odometry, const std::string& source = "");
  int num_pose_fixes_used() const { return num_pose_fixes_used_; }

  const RbpfOptions& options() const { return options_; }
  const std::vector<Particle>& particles() const { return particles_; }
  std::vector<double> NormalizedWeights() const;
  double Neff() const;
  int BestParticleIndex() const;
  // The particles' current poses: their weighted mean and covariance
  // (yaw averaged relative to the best particle's).
  Pose2 PoseMean(Eigen::Matrix3d* covariance) const;
  int num_updates() const { return num_updates_; }
  int num_resamplings() const { return num_resamplings_; }
  // Updates in which no particle's scan matched its map (each particle fell
  // back to its motion model, or to motion times a pose fix).
  int num_unmatched_updates() const { return num_unmatched_updates_; }
  bool initialized() const { return !particles_.empty(); }
  // The odometry pose of the last update.
  const Pose2& last_update_odometry() const { return last_odometry_; }
  // Time of the scan of the last update.
  double last_update_time_s() const { return scan_geometry_.time_s; }

  // Trajectory of a particle, oldest first.
  std::vector<TrajectoryNode> Trajectory(int particle) const;

  double MapEntropy() const;         // sum_i w_i H(m_i)   (Eq. 11, second term)
  double TrajectoryEntropy() const;  // Eq. 13 over places
  // Belief
  std::string Name() const override { return "rbpf"; }
  double Entropy() const override { return TrajectoryEntropy() + MapEntropy(); }
  std::unique_ptr<Belief> Clone() const override;
  // Simulates the scans a particle drawn by weight would see along 'path'
  // (ray casting in its map, beams stop at the first occupied or unknown
  // cell; Eq. 20) and integrates them as options().prediction says. The path
  // is in the best particle's frame; its relative motion is replayed from
  // every particle's pose.
  void IntegratePredictedObservations(const PlannedPath& path, Rng& rng) override;
  // What the predicted observations added so far expect to learn about
  // unknown cells (nats; included in MapEntropy()), and the statistics it is
  // valued with (nats per m^2 of unknown area a predicted beam covers).
  double PredictedUnknownInformation() const { return predicted_unknown_information_; }
  double LearnedInformationPerArea() const;
  // The unknown area the beams of 'scan' cover from 'pose_map_laser' in
  // 'map', as predicted beams count it (every prediction_beam_step-th beam).
  // Cells weighted by UnobservedMemory; 'first_marks' (optional) receives a
  // point of each coarse cell counted.
  // The area is weighted by depth into unknown space (UnknownFreePathM).
  // 'depth_bins_m2' (optional) is resized to kDepthBins and the same area,
  // unweighted by depth, is added to it by depth (bins of kDepthBinM, the
  // last one open), for the calibration of LearnedInformationPerArea;
  // 'entered_m' (optional) receives per beam the distance at which it
  // entered unknown space (NaN: not cast, or it never did), for
  // LearnUnknownFreePath.
  double PredictedUnknownArea(const grid::OccupancyGrid& map, const LaserScan& scan,
                              const Pose2& pose_map_laser,
                              std::vector<Eigen::Vector2d>* first_marks = nullptr,
                              std::vector<double>* depth_bins_m2 = nullptr,
                              std::vector<double>* entered_m = nullptr) const;
  static constexpr double kDepthBinM = 0.05;
  static constexpr size_t kDepthBins = 400;
  const UnobservedMemory& unobserved_memory() const { return *unobserved_; }
  // Mean depth a real beam gets into space the map had as unknown before
  // its update (learned from the real scans, censored at the range), m; 0
  // until kMinFreePathStops beams stopped there. Predicted beams count an
  // unknown cell at depth d with exp(-d / this).
  double UnknownFreePathM() const;
  static constexpr int kMinFreePathStops = 50;

 private:
  void PredictWithWeights(const PlannedPath& path, Rng& rng);
  void PredictWithFullUpdates(const PlannedPath& path, Rng& rng);
  void Initialize(const LaserScan& scan);
  // 'w' are the normalized weights (NormalizedWeights()); returns the index
  // of the parent of each new particle.
  std::vector<size_t> Resample(const std::vector<double>& w);
  // The particles Resample would keep (its draw), without copying any.
  std::vector<size_t> ResampleIndices(const std::vector<double>& w);
  static double NeffOf(const std::vector<double>& w);
  void IntegrateScanIntoMaps(const LaserScan& scan, double time_s);
  // 'entered_m': PredictedUnknownArea's, for this scan before its update.
  void LearnUnknownFreePath(const LaserScan& scan, const std::vector<double>& entered_m);

  RbpfOptions options_;
  ScanMatcher matcher_;
  OdometryMotionModel motion_;
  Rng rng_;
  std::vector<Particle> particles_;
  Pose2 last_odometry_;
  LaserScan scan_geometry_;  // the last real scan, for predicted scans
  int num_updates_ = 0;
  int num_resamplings_ = 0;
  int num_unmatched_updates_ = 0;
  struct PoseFix {
    Pose2 z;
    Eigen::Matrix3d covariance;
    Pose2 odometry;
    std::string source;
  };
  std::vector<PoseFix> pending_fixes_;  // AddPoseFix, until the next update
  int num_pose_fixes_used_ = 0;
  double predicted_unknown_information_ = 0.0;
  // LearnedInformationPerArea: sums over the real updates.
  double learned_information_ = 0.0;
  std::vector<double> learned_depth_bins_m2_;  // area by depth (PredictedUnknownArea)
  // UnknownFreePathM: sums over the real updates.
  double free_path_exposure_m_ = 0.0;
  int free_path_stops_ = 0;
  bool predicting_ = false;                       // inside PredictWithFullUpdates
  std::shared_ptr<UnobservedMemory> unobserved_;  // copy on write (clones share it)
};

}  // namespace sightline::rbpf

#endif  // SIGHTLINE_ESTIMATION_RBPF_RBPF_H_
