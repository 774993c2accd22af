// The chi-square distribution, written out (no external special-function library):
//   regularized lower incomplete gamma P(a, x) by its series (x < a + 1) and by the Lentz continued
//   fraction of Q(a, x) = 1 - P(a, x) otherwise (Numerical Recipes ch. 6.2 style);
//   chi2_cdf(x; k) = P(k/2, x/2); the quantile by a safeguarded Newton / bisection root finder.
// Used by the chi-square gate of the estimators (estimation/common.hpp) and by the NEES bounds of
// coopnav_eval (two-sided 95 % bounds chi2_{M n}(0.025)/M, chi2_{M n}(0.975)/M).
#pragma once

namespace coopnav::estimation {

/// Regularized lower incomplete gamma P(a, x) = gamma(a, x) / Gamma(a), a > 0, x >= 0.
double regularized_lower_gamma(double a, double x);
/// CDF of the chi-square distribution with k > 0 degrees of freedom.
double chi2_cdf(double x, double k);
/// Inverse CDF: the x with chi2_cdf(x, k) = p, for 0 < p < 1 (throws std::invalid_argument otherwise).
/// Absolute accuracy ~1e-10 relative to x.
double chi2_quantile(double p, double k);

}  // namespace coopnav::estimation
