#include "coopnav/models/random.hpp"

#include <cmath>

#include "coopnav/models/angles.hpp"

namespace coopnav::models {

std::uint64_t splitmix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t robot, std::uint64_t stream) {
  return splitmix64(splitmix64(splitmix64(seed) ^ robot) ^ stream);
}

double Rng::uniform() {
  return static_cast<double>(engine_() >> 11) * 0x1.0p-53;  // top 53 bits -> [0, 1)
}

double Rng::normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  const double u1 = 1.0 - uniform();  // (0, 1]: log is finite
  const double u2 = uniform();
  const double r = std::sqrt(-2.0 * std::log(u1));
  const double theta = 2.0 * kPi * u2;
  spare_ = r * std::sin(theta);
  has_spare_ = true;
  return r * std::cos(theta);
}

Eigen::VectorXd Rng::normal(const Eigen::VectorXd& sigmas) {
  Eigen::VectorXd v(sigmas.size());
  for (Eigen::Index i = 0; i < sigmas.size(); ++i) v(i) = sigmas(i) * normal();
  return v;
}

Eigen::VectorXd Rng::gaussian(const Eigen::MatrixXd& cov) {
  Eigen::VectorXd w(cov.rows());
  for (Eigen::Index i = 0; i < w.size(); ++i) w(i) = normal();
  // cov = P^T L D L^T P; sample = P^T L sqrt(D) w. Works for singular (PSD) covariances too.
  Eigen::LDLT<Eigen::MatrixXd> ldlt(cov);
  const Eigen::VectorXd d = ldlt.vectorD().cwiseMax(0.0).cwiseSqrt();
  Eigen::VectorXd y = ldlt.matrixL() * d.cwiseProduct(w).eval();
  return ldlt.transpositionsP().transpose() * y;
}

}  // namespace coopnav::models
