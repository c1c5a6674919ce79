#include "estimation/rbpf/rbpf.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <tuple>

#include "estimation/geometry/error.h"
#include "estimation/geometry/parallel.h"

namespace sightline::rbpf {

namespace {

double LogSumExp(const std::vector<double>& v) {
  const double m = *std::max_element(v.begin(), v.end());
  if (!std::isfinite(m)) return m;
  double s = 0.0;
  for (double x : v) s += std::exp(x - m);
  return m + std::log(s);
}

// a - b over (x, y, yaw), the yaw difference wrapped.
Eigen::Vector3d Difference(const Pose2& a, const Pose2& b) {
  return Eigen::Vector3d(a.x - b.x, a.y - b.y, NormalizeAngle(a.yaw - b.yaw));
}

Pose2 Offset(const Pose2& a, const Eigen::Vector3d& d) {
  return Pose2(a.x + d.x(), a.y + d.y(), NormalizeAngle(a.yaw + d.z()));
}

// log N(e; 0, information^-1).
double GaussianLogDensity(const Eigen::Vector3d& e, const Eigen::Matrix3d& information) {
  return -0.5 * e.dot(information * e) +
         0.5 * (std::log(information.determinant()) - 3.0 * std::log(2.0 * M_PI));
}

// Stream id of particle i at update t (Rng::Fork).
uint64_t Stream(int update, int particle) {
  return (static_cast<uint64_t>(update) << 20) ^ static_cast<uint64_t>(particle);
}

void CheckScan(const LaserScan& scan) {
  if (!scan.pose_odom_robot.IsFinite() || !scan.pose_odom_laser.IsFinite()) {
    throw InputError("scan at t=" + std::to_string(scan.time_s) + ": non-finite odometry pose");
  }
  for (double r : scan.ranges_m) {
    if (!std::isfinite(r) || r < 0) {
      throw InputError("scan at t=" + std::to_string(scan.time_s) +
                       ": range is negative or not finite");
    }
  }
}

}  // namespace

bool RbpfOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why != nullptr) *why = m;
    return false;
  };
  if (num_particles < 1) return fail("num_particles must be >= 1");
  if (!grid.IsValid(why) || !matcher.IsValid(why)) return false;
  for (double a : motion_alphas)
    if (!(a >= 0) || !std::isfinite(a)) return fail("motion alphas must be >= 0");
  if (!(linear_update_m >= 0) || !(angular_update_rad >= 0)) return fail("update distances");
  if (!(resample_threshold >= 0 && resample_threshold <= 1)) {
    return fail("resample_threshold must be in [0, 1]");
  }
  if (!(proposal_linear_range_m > 0) || !(proposal_angular_range_rad > 0) || proposal_steps < 1 ||
      proposal_steps > 4) {
    return fail("proposal ranges must be > 0 and proposal_steps in [1, 4]");
  }
  if (!(observation_gain > 0)) return fail("observation_gain must be > 0");
  if (!(place_cell_m > 0)) return fail("place_cell_m must be > 0");
  return true;
}

RbpfMapper::RbpfMapper(const RbpfOptions& options, uint64_t seed)
    : options_(options),
      matcher_(options.matcher),
      motion_(options.motion_alphas),
      rng_(seed),
      unobserved_(std::make_shared<UnobservedMemory>()) {
  std::string why;
  if (!options_.IsValid(&why)) throw InputError("RBPF options: " + why);
  unobserved_->cell_m = options_.unknown_coverage_cell_m;
}

void RbpfMapper::Initialize(const LaserScan& scan) {
  Particle p(options_.grid);
  p.pose = scan.pose_odom_robot;
  p.map.IntegrateScan(scan.ranges_m, scan.angle_min_rad, scan.angle_increment_rad, scan.max_range_m,
                      p.pose * scan.pose_robot_laser());
  auto node = std::make_shared<TrajectoryNode>();
  node->pose = p.pose;
  node->time_s = scan.time_s;
  node->update = 0;
  p.node = node;
  particles_.assign(static_cast<size_t>(options_.num_particles), p);
  last_odometry_ = scan.pose_odom_robot;
}

UpdateReport RbpfMapper::AddScan(const LaserScan& scan) {
  CheckScan(scan);
  UpdateReport report;
  if (particles_.empty()) {
    Initialize(scan);
    scan_geometry_ = scan;
    report.updated = true;
    report.neff = options_.num_particles;
    return report;
  }
  const Pose2 moved = Between(last_odometry_, scan.pose_odom_robot);
  if (std::hypot(moved.x, moved.y) < options_.linear_update_m &&
      std::abs(moved.yaw) < options_.angular_update_rad) {
    return report;
  }
  scan_geometry_ = scan;
  ++num_updates_;
  const PreparedScan prepared = matcher_.Prepare(scan, options_.grid.resolution_m);
  const Pose2 odom_from = last_odometry_, odom_to = scan.pose_odom_robot;
  const int n = static_cast<int>(particles_.size());
  std::vector<char> matched(particles_.size(), 0);
  // The pose fixes since the last update, moved here by the odometry and
  // fused into one Gaussian N(fix, fix_information^-1).
  bool have_fix = false;
  Pose2 fix;
  Eigen::Matrix3d fix_information = Eigen::Matrix3d::Zero();
  if (!pending_fixes_.empty()) {
    // Per source: the average of its fixes (moved here) and of their
    // covariances; then the sources fused as independent, in information
    // form about the first one.
    std::map<std::string, std::vector<const PoseFix*>> by_source;
    for (const PoseFix& f : pending_fixes_) by_source[f.source].push_back(&f);
    Pose2 reference;
    bool have_reference = false;
    Eigen::Vector3d eta = Eigen::Vector3d::Zero();
    for (const auto& [source, fixes] : by_source) {
      Pose2 first;
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
      for (size_t k = 0; k < fixes.size(); ++k) {
        const PoseFix& f = *fixes[k];
        const Pose2 moved_fix = f.z * Between(f.odometry, odom_to);
        if (k == 0) first = moved_fix;
        mean += Difference(moved_fix, first) / static_cast<double>(fixes.size());
        cov += (f.covariance + motion_.PredictionCovariance(f.z, f.odometry, odom_to)) /
               static_cast<double>(fixes.size());
      }
      const Pose2 average = Offset(first, mean);
      if (!have_reference) {
        reference = average;
        have_reference = true;
      }
      const Eigen::Matrix3d info = cov.inverse();
      fix_information += info;
      eta += info * Difference(average, reference);
    }
    fix = Offset(reference, fix_information.ldlt().solve(eta));
    have_fix = fix_information.allFinite();
    num_pose_fixes_used_ += static_cast<int>(pending_fixes_.size());
    pending_fixes_.clear();
  }

  // 1. Proposal and weights, per particle.
  ParallelFor(n, options_.threads, [&](int i) {
    Particle& p = particles_[i];
    Rng rng = rng_.Fork(Stream(num_updates_, i));
    const Pose2 motion_predicted = OdometryMotionModel::Predict(p.pose, odom_from, odom_to);
    const bool laplace = options_.proposal == RbpfOptions::Proposal::kLaplace;
    const Eigen::Matrix3d motion_information =
        motion_.PredictionCovariance(p.pose, odom_from, odom_to).inverse();
    // The prior of the proposal: the motion model, times the fix if any
    // (the product of two Gaussians; its normalizer, the fix's likelihood
    // given the motion prediction, is part of the weight below through
    // fix_log_likelihood at the pose drawn or optimized).
    Pose2 predicted = motion_predicted;
    Eigen::Matrix3d prior_information = motion_information;
    if (have_fix) {
      prior_information = motion_information + fix_information;
      predicted = Offset(
          motion_predicted,
          prior_information.ldlt().solve(fix_information * Difference(fix, motion_predicted)));
    }
    const auto fix_log_likelihood = [&](const Pose2& x) {
      return have_fix ? GaussianLogDensity(Difference(fix, x), fix_information) : 0.0;
    };
    const MatchResult match =
        matcher_.Optimize(p.map, prepared, predicted, !laplace, &prior_information);
    double delta_log_weight;
    Pose2 new_pose;
    if (match.success && laplace) {
      const Eigen::Matrix3d& prior_info = prior_information;
      const MapEstimate est = matcher_.MapRefine(p.map, prepared, match.pose, predicted, prior_info,
                                                 options_.proposal_information_scale);
      const Eigen::LLT<Eigen::Matrix3d> info_llt(est.information);
      const double ll = matcher_.LogLikelihood(p.map, prepared, est.pose);
      if (info_llt.info() == Eigen::Success) {
        // Sigma = L^-T L^-1 for information = L L^T: sample = x* + L^-T n.
        const Eigen::Vector3d n3(rng.Gaussian(), rng.Gaussian(), rng.Gaussian());
        const Eigen::Vector3d d = info_llt.matrixU().solve(n3);
        new_pose = Pose2(est.pose.x + d.x(), est.pose.y + d.y(), est.pose.yaw + d.z());
        const double log_det_info =
            2.0 * info_llt.matrixL().toDenseMatrix().diagonal().array().log().sum();
        delta_log_weight = ll + motion_.LogLikelihood(p.pose, est.pose, odom_from, odom_to) +
                           fix_log_likelihood(est.pose) +
                           0.5 * (3.0 * std::log(2.0 * M_PI) - log_det_info);
      } else {
        new_pose = est.pose;
        delta_log_weight = ll + fix_log_likelihood(est.pose);
      }
      matched[i] = 1;
    } else if (match.success) {
      // Improved proposal around the optimum (Grisetti 2007, Eq. 9-12).
      const int k = options_.proposal_steps;
      const double dl = options_.proposal_linear_range_m / k;
      const double da = options_.proposal_angular_range_rad / k;
      std::vector<Eigen::Vector3d> xs;
      std::vector<double> log_tau;
      for (int ix = -k; ix <= k; ++ix)
        for (int iy = -k; iy <= k; ++iy)
          for (int ia = -k; ia <= k; ++ia) {
            const Pose2 x(match.pose.x + ix * dl, match.pose.y + iy * dl, match.pose.yaw + ia * da);
            const double ll = matcher_.LogLikelihood(p.map, prepared, x);
            xs.push_back(x.vector());
            log_tau.push_back(ll + motion_.LogLikelihood(p.pose, x, odom_from, odom_to) +
                              fix_log_likelihood(x));
          }
      const double log_eta = LogSumExp(log_tau);
      Eigen::Vector3d mu = Eigen::Vector3d::Zero();
      std::vector<double> w(xs.size());
      for (size_t j = 0; j < xs.size(); ++j) {
        w[j] = std::exp(log_tau[j] - log_eta);
        Eigen::Vector3d d = xs[j] - xs[xs.size() / 2];
        d.z() = NormalizeAngle(d.z());
        mu += w[j] * d;
      }
      Eigen::Matrix3d sigma = Eigen::Matrix3d::Zero();
      for (size_t j = 0; j < xs.size(); ++j) {
        Eigen::Vector3d d = xs[j] - xs[xs.size() / 2];
        d.z() = NormalizeAngle(d.z());
        d -= mu;
        sigma += w[j] * d * d.transpose();
      }
      mu += xs[xs.size() / 2];
      const Eigen::LLT<Eigen::Matrix3d> llt(sigma);
      Eigen::Vector3d sample = mu;
      if (llt.info() == Eigen::Success) {
        sample += llt.matrixL() * Eigen::Vector3d(rng.Gaussian(), rng.Gaussian(), rng.Gaussian());
      }
      new_pose = Pose2::FromVector(sample);
      delta_log_weight = log_eta;
      matched[i] = 1;
    } else if (have_fix) {
      // No match: sample the prior (motion times fix), weight by the scan's
      // likelihood and the fix's given the motion prediction.
      const Eigen::LLT<Eigen::Matrix3d> llt(prior_information);
      const Eigen::Vector3d n3(rng.Gaussian(), rng.Gaussian(), rng.Gaussian());
      new_pose = Offset(predicted, llt.matrixU().solve(n3));
      const Eigen::Matrix3d marginal =
          (motion_information.inverse() + fix_information.inverse()).inverse();
      delta_log_weight = matcher_.LogLikelihood(p.map, prepared, new_pose) +
                         GaussianLogDensity(Difference(fix, motion_predicted), marginal);
    } else {
      new_pose = motion_.Sample(p.pose, odom_from, odom_to, rng);
      delta_log_weight = matcher_.LogLikelihood(p.map, prepared, new_pose);
    }
    p.pose = new_pose;
    p.log_weight += delta_log_weight;
    p.total_log_weight += delta_log_weight;
  });
  for (char m : matched) report.matched_particles += m;
  if (report.matched_particles == 0) ++num_unmatched_updates_;

  // 2. Selective resampling.
  const std::vector<double> weights = NormalizedWeights();
  report.neff = NeffOf(weights);
  if (report.neff < options_.resample_threshold * n) {
    Resample(weights);
    report.resampled = true;
  }
  // 3. Map update. Real updates also learn what a beam into unknown space is
  // worth (LearnedInformationPerArea): the best particle's information gain
  // against the unknown area its beams covered before the update.
  last_odometry_ = odom_to;
  // Unknown cells the predicted beams reached but the real scan left
  // unknown are remembered (UnobservedMemory) and count less next time.
  const int best = BestParticleIndex();
  std::vector<Eigen::Vector2d> reached;
  std::vector<double> depth_bins, entered;
  const double area_before =
      predicting_ ? 0.0
                  : PredictedUnknownArea(particles_[best].map, scan,
                                         particles_[best].pose * scan.pose_robot_laser(), &reached,
                                         &depth_bins, &entered);
  const double information_before = particles_[best].map.Information();
  if (!predicting_) LearnUnknownFreePath(scan, entered);
  IntegrateScanIntoMaps(scan, scan.time_s);
  if (area_before > 0.0) {
    learned_depth_bins_m2_.resize(kDepthBins, 0.0);
    for (size_t k = 0; k < kDepthBins; ++k) learned_depth_bins_m2_[k] += depth_bins[k];
    learned_information_ += particles_[best].map.Information() - information_before;
  }
  if (!predicting_ && !reached.empty()) {
    if (unobserved_.use_count() > 1) unobserved_ = std::make_shared<UnobservedMemory>(*unobserved_);
    const grid::OccupancyGrid& map = particles_[best].map;
    for (const Eigen::Vector2d& p : reached) {
      if (!map.IsKnown(map.WorldToCell(p))) unobserved_->AddMiss(p);
    }
  }
  report.updated = true;
  return report;
}

void RbpfMapper::AddPoseFix(const Pose2& z_map_robot, const Eigen::Matrix3d& covariance,
                            const Pose2& odometry, const std::string& source) {
  if (!z_map_robot.IsFinite() || !odometry.IsFinite()) {
    throw InputError("RBPF pose fix: non-finite pose or odometry");
  }
  const Eigen::LLT<Eigen::Matrix3d> llt(covariance);
  if (!covariance.allFinite() || !covariance.isApprox(covariance.transpose(), 1e-9) ||
      llt.info() != Eigen::Success) {
    throw InputError("RBPF pose fix: the covariance is not symmetric positive definite");
  }
  if (particles_.empty()) return;
  pending_fixes_.push_back({z_map_robot, covariance, odometry, source});
}

std::vector<double> RbpfMapper::NormalizedWeights() const {
  std::vector<double> w(particles_.size(), 0.0);
  if (particles_.empty()) return w;
  const double gain = 1.0 / (options_.observation_gain * static_cast<double>(particles_.size()));
  double max_lw = -std::numeric_limits<double>::infinity();
  for (const Particle& p : particles_) max_lw = std::max(max_lw, p.log_weight);
  double sum = 0.0;
  for (size_t i = 0; i < particles_.size(); ++i) {
    w[i] = std::exp(gain * (particles_[i].log_weight - max_lw));
    sum += w[i];
  }
  for (double& x : w) x /= sum;
  return w;
}

double RbpfMapper::NeffOf(const std::vector<double>& w) {
  double s = 0.0;
  for (double x : w) s += x * x;
  return s > 0.0 ? 1.0 / s : 0.0;
}

double RbpfMapper::Neff() const { return NeffOf(NormalizedWeights()); }

int RbpfMapper::BestParticleIndex() const {
  int best = 0;
  for (size_t i = 1; i < particles_.size(); ++i) {
    if (particles_[i].total_log_weight > particles_[best].total_log_weight)
      best = static_cast<int>(i);
  }
  return best;
}

std::vector<size_t> RbpfMapper::ResampleIndices(const std::vector<double>& w) {
  // Low-variance (systematic) resampling, Thrun et al. 2005, Table 4.4.
  const size_t n = particles_.size();
  std::vector<size_t> chosen;
  chosen.reserve(n);
  const double step = 1.0 / static_cast<double>(n);
  double r = rng_.Uniform() * step;
  double c = w[0];
  size_t i = 0;
  for (size_t m = 0; m < n; ++m) {
    const double u = r + static_cast<double>(m) * step;
    while (u > c && i + 1 < n) c += w[++i];
    chosen.push_back(i);
  }
  ++num_resamplings_;
  return chosen;
}

std::vector<size_t> RbpfMapper::Resample(const std::vector<double>& w) {
  const std::vector<size_t> chosen = ResampleIndices(w);
  std::vector<Particle> next;
  next.reserve(chosen.size());
  for (const size_t i : chosen) {
    next.push_back(particles_[i]);
    next.back().log_weight = 0.0;
  }
  particles_ = std::move(next);
  return chosen;
}

void RbpfMapper::IntegrateScanIntoMaps(const LaserScan& scan, double time_s) {
  const Pose2 robot_laser = scan.pose_robot_laser();
  const int update = num_updates_;
  ParallelFor(static_cast<int>(particles_.size()), options_.threads, [&](int i) {
    Particle& p = particles_[i];
    p.map.IntegrateScan(scan.ranges_m, scan.angle_min_rad, scan.angle_increment_rad,
                        scan.max_range_m, p.pose * robot_laser);
    auto node = std::make_shared<TrajectoryNode>();
    node->pose = p.pose;
    node->time_s = time_s;
    node->update = update;
    node->parent = p.node;
    p.node = std::move(node);
  });
}

std::vector<TrajectoryNode> RbpfMapper::Trajectory(int particle) const {
  std::vector<TrajectoryNode> out;
  for (const TrajectoryNode* n = particles_.at(static_cast<size_t>(particle)).node.get();
       n != nullptr; n = n->parent.get()) {
    out.push_back(*n);
    out.back().parent.reset();
  }
  std::reverse(out.begin(), out.end());
  return out;
}

double RbpfMapper::MapEntropy() const {
  const std::vector<double> w = NormalizedWeights();
  double h = 0.0;
  for (size_t i = 0; i < particles_.size(); ++i) h += w[i] * particles_[i].map.Entropy();
  return h - predicted_unknown_information_;
}

void PoseMoments::Add(const Pose2& pose, const Pose2& reference, double weight) {
  const Eigen::Vector3d v = Difference(pose, reference);
  sum_ += weight * v;
  sum2_ += weight * v * v.transpose();
}

Eigen::Matrix3d PoseMoments::Covariance() const {
  const Eigen::Matrix3d cov = sum2_ - sum_ * sum_.transpose();
  return 0.5 * (cov + cov.transpose());
}

Pose2 RbpfMapper::PoseMean(Eigen::Matrix3d* covariance) const {
  if (particles_.empty()) throw InputError("the particle filter has no scan yet: no pose");
  const std::vector<double> w = NormalizedWeights();
  const Pose2& ref = particles_[static_cast<size_t>(BestParticleIndex())].pose;
  PoseMoments m;
  for (size_t i = 0; i < particles_.size(); ++i) m.Add(particles_[i].pose, ref, w[i]);
  if (covariance != nullptr) *covariance = m.Covariance();
  const Eigen::Vector3d& d = m.MeanOffset();
  return Pose2(ref.x + d.x(), ref.y + d.y(), NormalizeAngle(ref.yaw + d.z()));
}

double RbpfMapper::TrajectoryEntropy() const {
  if (particles_.empty()) return 0.0;
  const std::vector<double> w = NormalizedWeights();
  const int updates = num_updates_ + 1;
  // Weighted moments of the particles' poses per update, relative to the
  // best particle's pose at that update.
  std::vector<PoseMoments> moments(updates);
  std::vector<Pose2> ref(updates);
  const int best = BestParticleIndex();
  for (const TrajectoryNode* n = particles_[best].node.get(); n != nullptr; n = n->parent.get()) {
    ref[n->update] = n->pose;
  }
  // The lineages are walked back together, newest update first, until they
  // meet: from their common ancestor back every particle has the best
  // particle's node, whose offset from it is exactly zero, so those updates
  // are left as they are (zero moments) at O(particles x depth of the
  // disagreement) instead of O(particles x history), the same sums.
  std::vector<const TrajectoryNode*> cur(particles_.size());
  for (size_t i = 0; i < particles_.size(); ++i) cur[i] = particles_[i].node.get();
  while (true) {
    int newest = -1;
    bool met = true;
    for (const TrajectoryNode* n : cur) {
      met = met && n == cur[0];
      if (n != nullptr) newest = std::max(newest, n->update);
    }
    if (met || newest < 0) break;
    for (size_t i = 0; i < cur.size(); ++i) {
      if (cur[i] == nullptr || cur[i]->update != newest) continue;
      moments[newest].Add(cur[i]->pose, ref[newest], w[i]);
      cur[i] = cur[i]->parent.get();
    }
  }
  // Entropy of each update's Gaussian, Eq. 14: 0.5 log((2 pi e)^3 |Sigma|).
  // Sigma is floored at half a cell and half a degree per axis: a finite
  // particle set collapses to one pose far back in time (the paper's remark
  // that |Sigma| -> 0 there), and the floor keeps the entropy finite.
  const double floor_xy = std::pow(0.5 * options_.grid.resolution_m, 2);
  const double floor_yaw = std::pow(0.5 * M_PI / 180.0, 2);
  std::map<std::pair<int, int>, std::pair<double, int>> places;
  for (int t = 0; t < updates; ++t) {
    Eigen::Matrix3d cov = moments[t].Covariance();
    cov(0, 0) += floor_xy;
    cov(1, 1) += floor_xy;
    cov(2, 2) += floor_yaw;
    const double h = 0.5 * (3.0 * std::log(2.0 * M_PI * M_E) + std::log(cov.determinant()));
    const std::pair<int, int> place{static_cast<int>(std::floor(ref[t].x / options_.place_cell_m)),
                                    static_cast<int>(std::floor(ref[t].y / options_.place_cell_m))};
    auto& acc = places[place];
    acc.first += h;
    acc.second += 1;
  }
  double total = 0.0;
  for (const auto& [place, acc] : places) total += acc.first / acc.second;
  return total / static_cast<double>(places.size());
}

std::unique_ptr<Belief> RbpfMapper::Clone() const { return std::make_unique<RbpfMapper>(*this); }

int64_t UnobservedMemory::Key(const Eigen::Vector2d& p) const {
  const int64_t x = static_cast<int64_t>(std::floor(p.x() / cell_m));
  const int64_t y = static_cast<int64_t>(std::floor(p.y() / cell_m));
  return static_cast<int64_t>((static_cast<uint64_t>(x) << 32) ^
                              (static_cast<uint64_t>(y) & 0xffffffffULL));
}

double UnobservedMemory::Weight(const Eigen::Vector2d& p) const {
  const auto it = misses.find(Key(p));
  return it == misses.end() ? 1.0 : 1.0 / (1.0 + static_cast<double>(it->second));
}

void UnobservedMemory::AddMiss(const Eigen::Vector2d& p) {
  uint16_t& m = misses[Key(p)];
  if (m < 64) ++m;
}

namespace {

// Counts the unknown area predicted beams cover (Stachniss et al. 2005, Sec.
// V: the entropy change of a beam that reaches unknown cells is about
// proportional to the number of unknown cells it covers). Marks cells of a
// coarse bitmap over a box, so overlapping beams of one path count once.
// The chance that a beam gets 'depth' into unknown space when beams stop
// there at an exponentially distributed depth of mean 'free_path_m'
// (RbpfMapper::UnknownFreePathM; <= 0: no fading, 1).
double Reach(double depth, double free_path_m) {
  return free_path_m > 0.0 ? std::exp(-depth / free_path_m) : 1.0;
}

class UnknownAreaCounter {
 public:
  // 'memory' (may be null) weighs each coarse cell by how often real scans
  // were predicted to reach it and left it unknown (UnobservedMemory);
  // 'first_marks' (may be null) receives the first fine cell marked in each
  // coarse cell.
  // The coarse cells are those of the world grid of size cell_m (the
  // memory's cells when it has the same size).
  UnknownAreaCounter(const Eigen::Vector2d& min, const Eigen::Vector2d& max, double cell_m,
                     const UnobservedMemory* memory = nullptr,
                     std::vector<Eigen::Vector2d>* first_marks = nullptr)
      : cell_m_(cell_m), memory_(memory), first_marks_(first_marks) {
    x0_ = static_cast<int64_t>(std::floor(min.x() / cell_m));
    y0_ = static_cast<int64_t>(std::floor(min.y() / cell_m));
    w_ = std::max<int64_t>(1, static_cast<int64_t>(std::floor(max.x() / cell_m)) - x0_ + 1);
    h_ = std::max<int64_t>(1, static_cast<int64_t>(std::floor(max.y() / cell_m)) - y0_ + 1);
    slot_.assign(static_cast<size_t>(w_) * static_cast<size_t>(h_), -1);
  }
  // 'depth': how far into unknown space the beam was when it got here; a
  // cell several beams reach keeps the smallest (beams from nearby
  // viewpoints are stopped by the same unseen walls: their chances are
  // taken as fully correlated; as independent, a 24 m corridor path counted
  // its deep cells as surely seen, no better than without the fading).
  void Mark(const Eigen::Vector2d& p, double depth) {
    const int64_t x = static_cast<int64_t>(std::floor(p.x() / cell_m_)) - x0_;
    const int64_t y = static_cast<int64_t>(std::floor(p.y() / cell_m_)) - y0_;
    if (x < 0 || y < 0 || x >= w_ || y >= h_) return;
    int32_t& s = slot_[static_cast<size_t>(y) * static_cast<size_t>(w_) + static_cast<size_t>(x)];
    if (s < 0) {
      s = static_cast<int32_t>(cells_.size());
      cells_.push_back({memory_ != nullptr ? memory_->Weight(p) : 1.0, kUnmarked});
      if (first_marks_ != nullptr) first_marks_->push_back(p);
    }
    Cell& c = cells_[static_cast<size_t>(s)];
    c.depth = std::min(c.depth, static_cast<float>(depth));
  }
  // The marked area, each cell weighted by the memory and by the chance
  // exp(-depth / free_path_m) that a real beam gets that deep (free_path_m
  // <= 0: fully).
  double AreaM2(double free_path_m) const {
    double sum = 0.0;
    for (const Cell& c : cells_) sum += c.weight * Reach(c.depth, free_path_m);
    return sum * cell_m_ * cell_m_;
  }
  // Adds the memory-weighted marked area (m^2) by depth bin of width bin_m
  // (the last bin takes all deeper cells).
  void AddDepthHistogram(double bin_m, std::vector<double>* bins) const {
    for (const Cell& c : cells_) {
      const double d = std::isfinite(c.depth) ? std::max(0.0, c.depth / bin_m) : 1e9;
      const size_t b = std::min(bins->size() - 1, static_cast<size_t>(std::min(d, 1e9)));
      (*bins)[b] += c.weight * cell_m_ * cell_m_;
    }
  }

 private:
  static constexpr float kUnmarked = std::numeric_limits<float>::infinity();
  struct Cell {
    double weight;  // UnobservedMemory
    float depth;    // smallest depth a beam reached it at
  };
  double cell_m_;
  const UnobservedMemory* memory_;
  std::vector<Eigen::Vector2d>* first_marks_;
  int64_t x0_ = 0, y0_ = 0, w_ = 1, h_ = 1;
  std::vector<int32_t> slot_;  // bitmap cell -> index into cells_, -1: unmarked
  std::vector<Cell> cells_;
};

// Casts one predicted beam in 'map' (Stachniss et al. 2005, Eq. 20): the
// range to the first occupied cell, or NaN when the beam reaches an unknown
// cell first (nothing can be said about its length) or nothing within
// 'max_range_m'. From the first unknown cell on, the unknown cells it
// crosses are marked in 'counter' up to 'max_range_m' or the first occupied
// cell, with their depth into unknown space; the counter weighs each by the
// probability that a real beam gets that deep, exp(-depth / free path) (a
// beam stops in unknown space at an exponentially distributed depth,
// RbpfMapper::UnknownFreePathM). Without that a long path's predicted beams swept
// 8 m deep into every unknown region it passed, from many viewpoints, where
// real beams stop at the walls inside: the hospital's predicted gains per
// unit of new area were 2x the realized ones on short paths and 3.5-4.8x on
// paths over 20 m (session 5). 'first_unknown_m' (optional) receives the
// distance to the first unknown cell (NaN: none before the beam ended).
double CastPredictedBeam(const grid::OccupancyGrid& map, const Eigen::Vector2d& origin,
                         double angle, double max_range_m, UnknownAreaCounter* counter,
                         double* first_unknown_m = nullptr) {
  // Exact cell traversal (Amanatides & Woo 1987): a beam never slips through
  // the corner between two diagonal wall cells into the unknown behind.
  const Eigen::Vector2d dir(std::cos(angle), std::sin(angle));
  GridGeometry g;
  g.resolution_m = map.resolution_m();
  double range = std::numeric_limits<double>::quiet_NaN();
  double entered = std::numeric_limits<double>::quiet_NaN();
  const float occupied = map.occupied_log_odds();
  TraverseSegment(g, origin, origin + max_range_m * dir, [&](const CellIndex& c) {
    const grid::Cell& cell = map.At(c);  // IsOccupied and IsKnown with one tile lookup
    if (cell.log_odds > occupied) {
      if (std::isnan(entered)) range = std::max(0.0, (map.CellCenter(c) - origin).dot(dir));
      return false;
    }
    if (cell.observations > 0) return true;
    const double along = (map.CellCenter(c) - origin).dot(dir);
    if (std::isnan(entered)) entered = std::max(0.0, along);
    if (counter == nullptr) return false;
    counter->Mark(map.CellCenter(c), std::max(0.0, along - entered));
    return true;
  });
  if (first_unknown_m != nullptr) *first_unknown_m = entered;
  return range;
}

}  // namespace

double RbpfMapper::LearnedInformationPerArea() const {
  // The information real updates gained per unit of the unknown area their
  // beams covered when cast as predicted beams before the update: the paper's
  // "statistics about the average change of map entropy introduced by
  // integrating a beam which reaches an unknown cell". Before enough
  // experience, the best map's mean information per observed area.
  // The area is re-weighted with today's free path (the depth histogram of
  // all calibration scans), so early scans taken before the free path was
  // known count on the same footing as the predictions that use the rate.
  double area = 0.0;
  const double free_path = UnknownFreePathM();
  for (size_t k = 0; k < learned_depth_bins_m2_.size(); ++k) {
    const double depth = (static_cast<double>(k) + 0.5) * kDepthBinM;
    area += learned_depth_bins_m2_[k] * Reach(depth, free_path);
  }
  if (area >= 1.0) return learned_information_ / area;
  if (particles_.empty()) return 0.0;
  const grid::OccupancyGrid& m = particles_[BestParticleIndex()].map;
  return m.KnownAreaM2() > 0.0 ? m.Information() / m.KnownAreaM2() : 0.0;
}

double RbpfMapper::PredictedUnknownArea(const grid::OccupancyGrid& map, const LaserScan& scan,
                                        const Pose2& pose_map_laser,
                                        std::vector<Eigen::Vector2d>* first_marks,
                                        std::vector<double>* depth_bins_m2,
                                        std::vector<double>* entered_m) const {
  const double range = std::min(scan.max_range_m, options_.grid.max_integration_range_m);
  const Eigen::Vector2d o = pose_map_laser.translation();
  UnknownAreaCounter counter(o.array() - range, o.array() + range, options_.unknown_coverage_cell_m,
                             unobserved_.get(), first_marks);
  const size_t stride = static_cast<size_t>(std::max(1, options_.prediction_beam_step));
  if (entered_m != nullptr) entered_m->assign(scan.ranges_m.size(), std::nan(""));
  for (size_t b = 0; b < scan.ranges_m.size(); b += stride) {
    CastPredictedBeam(map, o, pose_map_laser.yaw + scan.BeamAngle(b), range, &counter,
                      entered_m != nullptr ? &(*entered_m)[b] : nullptr);
  }
  if (depth_bins_m2 != nullptr) {
    depth_bins_m2->resize(kDepthBins, 0.0);
    counter.AddDepthHistogram(kDepthBinM, depth_bins_m2);
  }
  return counter.AreaM2(UnknownFreePathM());
}

void RbpfMapper::LearnUnknownFreePath(const LaserScan& scan, const std::vector<double>& entered_m) {
  // How deep the real beams got into what the map had as unknown: each beam
  // that entered unknown space at d0 and returned a hit at r adds r - d0 of
  // exposure and one stop; one that returned nothing within range adds
  // range - d0 of exposure (censored). The maximum-likelihood mean of an
  // exponential stopping depth is exposure / stops.
  const double range = std::min(scan.max_range_m, options_.grid.max_integration_range_m);
  for (size_t b = 0; b < scan.ranges_m.size() && b < entered_m.size(); ++b) {
    const double entered = entered_m[b];
    if (std::isnan(entered)) continue;  // not cast, or no unknown before the beam ended
    const double r = scan.ranges_m[b];
    if (!(r > 0.0)) continue;  // no reading (0 or NaN: carries no information)
    const bool hit = r < range;
    if (hit && r <= entered) continue;  // stopped before the unknown (the map was wrong)
    free_path_exposure_m_ += (hit ? r : range) - entered;
    free_path_stops_ += hit ? 1 : 0;
  }
}

double RbpfMapper::UnknownFreePathM() const {
  // Before enough experience: no attenuation (every reached cell counts).
  if (!options_.attenuate_unknown_beams || free_path_stops_ < kMinFreePathStops) return 0.0;
  return std::max(options_.grid.resolution_m, free_path_exposure_m_ / free_path_stops_);
}

void RbpfMapper::IntegratePredictedObservations(const PlannedPath& path, Rng& rng) {
  if (particles_.empty() || path.poses_map_robot.size() < 2) return;
  pending_fixes_.clear();  // real measurements, not for the predicted updates
  if (options_.prediction == RbpfOptions::Prediction::kFullUpdate) {
    PredictWithFullUpdates(path, rng);
  } else {
    PredictWithWeights(path, rng);
  }
}

namespace {
// Draws a particle index by weight (Stachniss et al. 2005, Eq. 20).
size_t DrawByWeight(const std::vector<double>& w, Rng& rng) {
  double u = rng.Uniform(), c = 0.0;
  size_t v = 0;
  for (; v + 1 < w.size(); ++v) {
    c += w[v];
    if (u < c) break;
  }
  return v;
}

// The path's poses where the filter would update (relative to the first).
std::vector<Pose2> UpdatePoses(const PlannedPath& path, double linear_m, double angular_rad) {
  std::vector<Pose2> out;
  const Pose2& start = path.poses_map_robot.front();
  Pose2 last = start;
  for (size_t k = 1; k < path.poses_map_robot.size(); ++k) {
    const Pose2& pose = path.poses_map_robot[k];
    const Pose2 moved = Between(last, pose);
    if (std::hypot(moved.x, moved.y) >= linear_m || std::abs(moved.yaw) >= angular_rad ||
        k + 1 == path.poses_map_robot.size()) {
      out.push_back(Between(start, pose));
      last = pose;
    }
  }
  return out;
}
}  // namespace

void RbpfMapper::PredictWithWeights(const PlannedPath& path, Rng& rng) {
  // The scan matcher of a real update re-localizes each particle in its own
  // map, and Grisetti's weight eta is then dominated by how far that match
  // lies from the particle's motion prediction (each particle's map is
  // consistent with its own trajectory, so the scan likelihoods at the
  // matches are alike). A particle's map around a place was built from its
  // own trajectory pose at the update that mapped it, so the match is taken
  // through that correspondence: where the source particle v is at x_v, near
  // its trajectory node k (the nearest within laser range whose place the
  // predicted scan sees), particle i matches at x_i = node_i[k] (+)
  // (node_v[k] (-) x_v). While the robot retraces mapped ground the match
  // agrees with the tracked prediction; where it re-enters places mapped
  // long ago over new terrain (a loop closure), the particles' different
  // drift hypotheses show as discrepancies, the weights concentrate and
  // resampling prunes whole trajectory hypotheses: the trajectory entropy
  // falls (Stachniss et al. 2005, Sec. V; Fig. 7). Over unknown terrain the
  // particles follow the motion model. O(path length x particles).
  const std::vector<Pose2> steps =
      UpdatePoses(path, std::max(options_.linear_update_m, options_.prediction_update_m),
                  options_.angular_update_rad);
  if (steps.empty()) return;
  const size_t n = particles_.size();
  const size_t v = DrawByWeight(NormalizedWeights(), rng);
  const grid::OccupancyGrid source_map = particles_[v].map;  // shares tiles
  const Pose2 source_start = particles_[v].pose;
  // Every particle's trajectory by update index (the history before the path).
  const int history = num_updates_ + 1;
  std::vector<std::vector<Pose2>> nodes(n, std::vector<Pose2>(static_cast<size_t>(history)));
  std::vector<std::vector<char>> has(n, std::vector<char>(static_cast<size_t>(history), 0));
  for (size_t i = 0; i < n; ++i) {
    for (const TrajectoryNode* t = particles_[i].node.get(); t != nullptr; t = t->parent.get()) {
      if (t->update < 0 || t->update >= history) continue;
      nodes[i][static_cast<size_t>(t->update)] = t->pose;
      has[i][static_cast<size_t>(t->update)] = 1;
    }
  }
  std::vector<size_t> lineage(n);                 // particle -> its history row
  for (size_t i = 0; i < n; ++i) lineage[i] = i;  // and whose map it has

  const Pose2 robot_laser = scan_geometry_.pose_robot_laser();
  const double range = std::min(scan_geometry_.max_range_m, options_.grid.max_integration_range_m);
  Eigen::Vector2d lo = source_start.translation(), hi = lo;
  for (const Pose2& rel : steps) {
    const Eigen::Vector2d p = (source_start * rel).translation();
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  UnknownAreaCounter counter(lo.array() - range - 1.0, hi.array() + range + 1.0,
                             options_.unknown_coverage_cell_m, unobserved_.get());
  const size_t stride = static_cast<size_t>(std::max(1, options_.prediction_beam_step));
  // Accuracy of a match (the matcher's basin; Grisetti's proposal is much
  // tighter, so this is conservative) and the scale that undoes the
  // observation gain of NormalizedWeights for this calibrated likelihood.
  const Eigen::Vector3d match_sigma(0.05, 0.05, 0.02);
  const double unscale = options_.observation_gain * static_cast<double>(n);
  // One generator per particle for the whole path: forking one per particle
  // and step (as the real updates do) cost a sixth of a decision in seeding.
  std::vector<Rng> particle_rng;
  particle_rng.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    particle_rng.push_back(rng.Fork(Stream(num_updates_ + 1, static_cast<int>(i))));
  }
  Pose2 previous;  // identity: the path's start
  double time_s = scan_geometry_.time_s;
  for (const Pose2& rel : steps) {
    const Pose2 x_v = source_start * rel;
    const Pose2 laser = x_v * robot_laser;
    size_t cast = 0, hits = 0;
    for (size_t b = 0; b < scan_geometry_.ranges_m.size(); b += stride) {
      const double r = CastPredictedBeam(source_map, laser.translation(),
                                         laser.yaw + scan_geometry_.BeamAngle(b), range, &counter);
      ++cast;
      hits += std::isfinite(r) ? 1 : 0;
    }
    const double unseen = cast > 0 ? 1.0 - static_cast<double>(hits) / cast : 1.0;
    // The source's nearest trajectory node whose place this scan sees.
    int k = -1;
    if (unseen < 0.5) {
      double best = range * range;
      const std::vector<Pose2>& src = nodes[lineage[v]];
      for (int t = 0; t < history; ++t) {
        if (!has[lineage[v]][static_cast<size_t>(t)]) continue;
        const double d2 =
            (src[static_cast<size_t>(t)].translation() - x_v.translation()).squaredNorm();
        if (d2 < best) {
          best = d2;
          k = t;
        }
      }
    }
    std::array<double, 4> alphas = options_.motion_alphas;
    for (double& a : alphas) a *= std::max(unseen, 0.05);
    const OdometryMotionModel motion(alphas);
    ++num_updates_;
    time_s += 0.1;
    const Pose2 local = k >= 0 ? Between(nodes[lineage[v]][static_cast<size_t>(k)], x_v) : Pose2();
    for (size_t i = 0; i < n; ++i) {
      Particle& p = particles_[i];
      const Pose2 predicted = motion.Sample(p.pose, previous, rel, particle_rng[i]);
      const size_t row = lineage[i];
      if (k >= 0 && has[row][static_cast<size_t>(k)]) {
        const Pose2 match = nodes[row][static_cast<size_t>(k)] * local;
        const Pose2 d = Between(predicted, match);
        const double ll =
            -0.5 * (std::pow(d.x / match_sigma.x(), 2) + std::pow(d.y / match_sigma.y(), 2) +
                    std::pow(NormalizeAngle(d.yaw) / match_sigma.z(), 2));
        p.log_weight += unscale * ll;
        p.total_log_weight += unscale * ll;
        p.pose = match;
      } else {
        p.pose = predicted;
      }
      auto node = std::make_shared<TrajectoryNode>();
      node->pose = p.pose;
      node->time_s = time_s;
      node->update = num_updates_;
      node->parent = p.node;
      p.node = std::move(node);
    }
    const std::vector<double> w = NormalizedWeights();
    if (NeffOf(w) < options_.resample_threshold * static_cast<double>(n)) {
      // As Resample, but the maps (which a prediction leaves alone) follow
      // once after the path: copying them at every resampling was a tenth
      // of a decision.
      const std::vector<size_t> chosen = ResampleIndices(w);
      std::vector<size_t> next(n);
      std::vector<std::tuple<Pose2, double, std::shared_ptr<const TrajectoryNode>>> moved;
      moved.reserve(n);
      for (size_t i = 0; i < n; ++i) {
        const Particle& from = particles_[chosen[i]];
        moved.emplace_back(from.pose, from.total_log_weight, from.node);
        next[i] = lineage[chosen[i]];
      }
      for (size_t i = 0; i < n; ++i) {
        Particle& p = particles_[i];
        std::tie(p.pose, p.total_log_weight, p.node) = std::move(moved[i]);
        p.log_weight = 0.0;
      }
      lineage = std::move(next);
    }
    last_odometry_ = last_odometry_ * Between(previous, rel);
    previous = rel;
  }
  std::vector<grid::OccupancyGrid> maps;
  maps.reserve(n);
  for (size_t i = 0; i < n; ++i) maps.push_back(particles_[lineage[i]].map);  // shares tiles
  for (size_t i = 0; i < n; ++i) particles_[i].map = std::move(maps[i]);
  predicted_unknown_information_ +=
      counter.AreaM2(UnknownFreePathM()) * LearnedInformationPerArea();
}

void RbpfMapper::PredictWithFullUpdates(const PlannedPath& path, Rng& rng) {
  const Particle& source = particles_[DrawByWeight(NormalizedWeights(), rng)];
  const grid::OccupancyGrid source_map = source.map;  // shares tiles, survives resampling
  // The path is planned in the best particle's frame; replay its relative
  // motion as odometry from the current odometry pose.
  const Pose2 start = path.poses_map_robot.front();
  const Pose2 source_start = source.pose;
  const Pose2 odom_start = last_odometry_;
  const Pose2 robot_laser = scan_geometry_.pose_robot_laser();
  const double range = std::min(scan_geometry_.max_range_m, options_.grid.max_integration_range_m);
  double time_s = scan_geometry_.time_s;
  double unknown_area = 0.0;
  predicting_ = true;
  for (size_t k = 1; k < path.poses_map_robot.size(); ++k) {
    const Pose2 rel = Between(start, path.poses_map_robot[k]);
    LaserScan scan = scan_geometry_;
    time_s += 0.1;
    scan.time_s = time_s;
    scan.pose_odom_robot = odom_start * rel;
    scan.pose_odom_laser = scan.pose_odom_robot * robot_laser;
    const Pose2 laser = source_start * rel * robot_laser;
    UnknownAreaCounter counter(laser.translation().array() - range,
                               laser.translation().array() + range,
                               options_.unknown_coverage_cell_m, unobserved_.get());
    for (size_t b = 0; b < scan.ranges_m.size(); ++b) {
      const double r = CastPredictedBeam(source_map, laser.translation(),
                                         laser.yaw + scan.BeamAngle(b), range, &counter);
      scan.ranges_m[b] = std::isfinite(r) ? r : 0.0;  // 0: carries no information
    }
    if (AddScan(scan).updated) unknown_area += counter.AreaM2(UnknownFreePathM());
  }
  predicting_ = false;
  predicted_unknown_information_ += unknown_area * LearnedInformationPerArea();
}

}  // namespace sightline::rbpf
