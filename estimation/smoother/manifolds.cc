#include "estimation/smoother/manifolds.h"

#include "estimation/geometry/pose2.h"

namespace sightline::smoother {

namespace {
void SetIdentity3(double* m) {
  for (int k = 0; k < 9; ++k) m[k] = (k % 4 == 0) ? 1.0 : 0.0;
}
}  // namespace

bool Se2Manifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  x_plus_delta[0] = x[0] + delta[0];
  x_plus_delta[1] = x[1] + delta[1];
  x_plus_delta[2] = NormalizeAngle(x[2] + delta[2]);
  return true;
}

bool Se2Manifold::PlusJacobian(const double* /*x*/, double* jacobian) const {
  SetIdentity3(jacobian);
  return true;
}

bool Se2Manifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  y_minus_x[0] = y[0] - x[0];
  y_minus_x[1] = y[1] - x[1];
  y_minus_x[2] = NormalizeAngle(y[2] - x[2]);
  return true;
}

bool Se2Manifold::MinusJacobian(const double* /*x*/, double* jacobian) const {
  SetIdentity3(jacobian);
  return true;
}

}  // namespace sightline::smoother
