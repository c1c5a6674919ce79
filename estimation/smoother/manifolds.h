// Manifolds of the smoother's pose parameter blocks.
//
// Parameter block layouts (shared by every factor in factors.h):
//   SE(2): [x, y, yaw]                      (m, m, rad)
//   SE(3): [tx, ty, tz, qx, qy, qz, qw]     (m; unit quaternion in Eigen's coeffs() order)
// Both are treated as the product of a Euclidean translation and a rotation
// group (R^2 x SO(2), R^3 x SO(3)): the translation moves additively, the
// rotation on its own group, so Plus never leaves the manifold and Minus is
// its local inverse (Ceres 2.1 Manifold semantics, checked with
// EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD in tests/estimation/smoother).
#ifndef SIGHTLINE_ESTIMATION_SMOOTHER_MANIFOLDS_H_
#define SIGHTLINE_ESTIMATION_SMOOTHER_MANIFOLDS_H_

#include <ceres/manifold.h>
#include <ceres/product_manifold.h>

namespace sightline::smoother {

inline constexpr int kPose2Size = 3;
inline constexpr int kPose3Size = 7;

// R^2 x SO(2) on [x, y, yaw]: Plus(x, d) = [x + dx, y + dy, wrap(yaw + dyaw)],
// Minus(b, a) = [b_xy - a_xy, wrap(b_yaw - a_yaw)]; both Jacobians are the
// identity. The yaw stays in [-pi, pi), so a pose printed after a solve reads
// like its input.
class Se2Manifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 3; }
  int TangentSize() const override { return 3; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

// R^3 x SO(3) on [t, q]: the translation is additive, the quaternion moves by
// Ceres' EigenQuaternionManifold, q <- [cos|d|, sin|d| d/|d|] * q: a
// world-frame (left) turn by the angle 2|d| about d, i.e. by the rotation
// vector 2d (Ceres' tangent is half the rotation vector). The tangent is
// [d_t, d], the order of the marginal covariances the smoother reports for
// SE(3) blocks, which PoseGraphSmoother::ComputeCovariances scales to the
// rotation vector 2d.
using Se3Manifold =
    ceres::ProductManifold<ceres::EuclideanManifold<3>, ceres::EigenQuaternionManifold>;

}  // namespace sightline::smoother

#endif  // SIGHTLINE_ESTIMATION_SMOOTHER_MANIFOLDS_H_
