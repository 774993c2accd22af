#include "coopnav/estimation/chi_square.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace coopnav::estimation {

namespace {

constexpr int kMaxIterations = 10000;
constexpr double kEps = 1e-16;
constexpr double kTiny = 1e-300;

/// P(a, x) by the series gamma(a,x) = e^-x x^a sum_n x^n / (a (a+1) ... (a+n)), good for x < a + 1.
double lower_gamma_series(double a, double x) {
  double term = 1.0 / a;
  double sum = term;
  double ap = a;
  for (int n = 0; n < kMaxIterations; ++n) {
    ap += 1.0;
    term *= x / ap;
    sum += term;
    if (std::fabs(term) < std::fabs(sum) * kEps) break;
  }
  return sum * std::exp(-x + a * std::log(x) - std::lgamma(a));
}

/// Q(a, x) = 1 - P(a, x) by the continued fraction (modified Lentz), good for x >= a + 1.
double upper_gamma_continued_fraction(double a, double x) {
  double b = x + 1.0 - a;
  double c = 1.0 / kTiny;
  double d = 1.0 / b;
  double h = d;
  for (int i = 1; i < kMaxIterations; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::fabs(d) < kTiny) d = kTiny;
    c = b + an / c;
    if (std::fabs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::fabs(delta - 1.0) < kEps) break;
  }
  return std::exp(-x + a * std::log(x) - std::lgamma(a)) * h;
}

}  // namespace

double regularized_lower_gamma(double a, double x) {
  if (!(a > 0.0) || x < 0.0 || std::isnan(x)) {
    throw std::invalid_argument("regularized_lower_gamma: need a > 0, x >= 0");
  }
  if (x == 0.0) return 0.0;
  if (std::isinf(x)) return 1.0;
  if (x < a + 1.0) return lower_gamma_series(a, x);
  return 1.0 - upper_gamma_continued_fraction(a, x);
}

double chi2_cdf(double x, double k) {
  if (!(k > 0.0)) throw std::invalid_argument("chi2_cdf: need k > 0");
  if (x <= 0.0) return 0.0;
  return regularized_lower_gamma(0.5 * k, 0.5 * x);
}

double chi2_quantile(double p, double k) {
  if (!(p > 0.0 && p < 1.0)) {
    throw std::invalid_argument("chi2_quantile: need 0 < p < 1, got " + std::to_string(p));
  }
  if (!(k > 0.0)) throw std::invalid_argument("chi2_quantile: need k > 0");
  // Bracket [lo, hi] with cdf(lo) <= p <= cdf(hi).
  double lo = 0.0;
  double hi = std::max(1.0, k);
  while (chi2_cdf(hi, k) < p) {
    lo = hi;
    hi *= 2.0;
    if (hi > 1e12) throw std::runtime_error("chi2_quantile: failed to bracket");
  }
  // Start from the Wilson-Hilferty approximation, clamped into the bracket.
  double x = 0.5 * (lo + hi);
  {
    // Normal quantile by a few bisection steps of erfc is overkill; a coarse guess is enough.
    const double h = 2.0 / (9.0 * k);
    const double zp = std::sqrt(2.0) * (2.0 * p - 1.0);  // crude; refined by Newton below
    const double wh = k * std::pow(1.0 - h + zp * std::sqrt(h), 3.0);
    if (wh > lo && wh < hi) x = wh;
  }
  // Safeguarded Newton: the density is the derivative of the CDF; fall back to bisection whenever a
  // Newton step leaves the bracket or does not shrink the residual fast enough.
  const double half_k = 0.5 * k;
  const double log_norm = -half_k * std::log(2.0) - std::lgamma(half_k);
  for (int it = 0; it < 200; ++it) {
    const double f = chi2_cdf(x, k) - p;
    if (f < 0.0) {
      lo = x;
    } else {
      hi = x;
    }
    if (std::fabs(f) < 1e-15 || (hi - lo) <= 1e-13 * std::max(1.0, x)) break;
    const double density = std::exp(log_norm + (half_k - 1.0) * std::log(x) - 0.5 * x);
    double next = (density > 0.0 && std::isfinite(density)) ? x - f / density
                                                              : std::numeric_limits<double>::quiet_NaN();
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    x = next;
  }
  return x;
}

}  // namespace coopnav::estimation
