// The standard odometry motion model (Thrun, Burgard, Fox, "Probabilistic
// Robotics", 2005, Sec. 5.4): the odometry increment between two readings is
// decomposed into a rotation rot1, a translation trans and a rotation rot2,
// each corrupted by zero-mean Gaussian noise with variance
//   rot1, rot2:  alpha1 * rot^2 + alpha2 * trans^2
//   trans:       alpha3 * trans^2 + alpha4 * (rot1^2 + rot2^2)
// (Table 5.5 for the density, Table 5.6 for sampling).
#ifndef SIGHTLINE_ESTIMATION_RBPF_MOTION_MODEL_H_
#define SIGHTLINE_ESTIMATION_RBPF_MOTION_MODEL_H_

#include <Eigen/Core>
#include <array>

#include "estimation/geometry/pose2.h"
#include "estimation/geometry/random.h"

namespace sightline::rbpf {

struct OdometryIncrement {
  double rot1 = 0.0, trans = 0.0, rot2 = 0.0;
};

// Below this translation the heading of the motion is undefined and rot1 is
// taken as 0 (a turn in place is all rot2).
inline constexpr double kMinTranslationForHeadingM = 1e-4;

OdometryIncrement Decompose(const Pose2& odom_from, const Pose2& odom_to);
Pose2 ApplyIncrement(const Pose2& pose, const OdometryIncrement& u);

class OdometryMotionModel {
 public:
  // alphas as in Probabilistic Robotics Table 5.6 (variance coefficients).
  explicit OdometryMotionModel(const std::array<double, 4>& alphas) : alphas_(alphas) {}

  // Samples the pose after the robot moved from 'pose' while the odometry
  // went from 'odom_from' to 'odom_to'.
  Pose2 Sample(const Pose2& pose, const Pose2& odom_from, const Pose2& odom_to, Rng& rng) const;
  // The noise-free prediction: pose ⊕ (odom_from^-1 odom_to).
  static Pose2 Predict(const Pose2& pose, const Pose2& odom_from, const Pose2& odom_to);
  // log p(to | from, u): the model linearized around the prediction, i.e. a
  // Gaussian on (x, y, yaw) with covariance J diag(Variances) J^T, J the
  // Jacobian of ApplyIncrement w.r.t. (rot1, trans, rot2). Table 5.5's exact
  // density decomposes 'to - from' into rot1/trans/rot2 itself, which is
  // ill-conditioned for the millimetre offsets the improved proposal
  // evaluates (rot1 = atan2 of a tiny displacement); the linearized form is
  // smooth there and is what EKF-style prediction uses as well.
  double LogLikelihood(const Pose2& from, const Pose2& to, const Pose2& odom_from,
                       const Pose2& odom_to) const;
  // Covariance of the predicted pose (x, y, yaw) given an exact 'from'.
  Eigen::Matrix3d PredictionCovariance(const Pose2& from, const Pose2& odom_from,
                                       const Pose2& odom_to) const;
  // Variances of (rot1, trans, rot2) for an increment, floored so that a
  // standing robot still has a proper density.
  std::array<double, 3> Variances(const OdometryIncrement& u) const;

 private:
  std::array<double, 4> alphas_;
};

}  // namespace sightline::rbpf

#endif  // SIGHTLINE_ESTIMATION_RBPF_MOTION_MODEL_H_
