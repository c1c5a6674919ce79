// The chi-square distribution, for innovation gates and NEES bounds
// (Bar-Shalom, Li, Kirubarajan, "Estimation with Applications to Tracking
// and Navigation", 2001, Sec. 1.4.17 and 5.4.2).
#ifndef SIGHTLINE_ESTIMATION_CAMNET_CHI_SQUARE_H_
#define SIGHTLINE_ESTIMATION_CAMNET_CHI_SQUARE_H_

namespace sightline::camnet {

// P(X <= x) for X ~ chi^2('dof'): the regularized lower incomplete gamma
// function P(dof/2, x/2), by its power series below a + 1 and its continued
// fraction above (Abramowitz & Stegun 6.5.29 and 6.5.31).
double ChiSquareCdf(double x, double dof);
// The 'p'-quantile (0 < p < 1), by bisection on ChiSquareCdf.
double ChiSquareQuantile(double p, double dof);

// Two-sided 'confidence' (e.g. 0.95) interval for the average of 'runs'
// independent NEES values of 'dof' degrees of freedom each: runs * average is
// chi^2(runs * dof) for a consistent filter (Bar-Shalom et al. 2001, Eq.
// 5.4.2-5 to 5.4.2-8).
struct NeesBounds {
  double lower = 0.0;
  double upper = 0.0;
};
NeesBounds AverageNeesBounds(double total_dof, double runs, double confidence);

}  // namespace sightline::camnet

#endif  // SIGHTLINE_ESTIMATION_CAMNET_CHI_SQUARE_H_
