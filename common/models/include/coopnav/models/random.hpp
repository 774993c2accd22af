// Deterministic random numbers for simulation and tests.
//
// Why not <random>'s distributions: std::normal_distribution and friends are implementation-defined, so the
// same seed gives different numbers with libstdc++ and libc++ (and across versions). The engine
// std::mt19937_64 is fully specified by the standard; on top of it we use our own uniform and Box-Muller
// normal, so every draw is bit-reproducible wherever the same libm is used.
//
// Stream seeding: every (scenario seed, robot id, stream id) triple gets its own engine, seeded with
//   mix_seed(seed, robot, stream) = splitmix64(splitmix64(splitmix64(seed) ^ robot) ^ stream)
// (splitmix64 = Steele, Lea, Flood, "Fast splittable pseudorandom number generators", OOPSLA 2014; the finalizer
// of java.util.SplittableRandom). Each stage is a bijection with full avalanche, so nearby triples give unrelated
// seeds, and one robot's or sensor's draws never shift another's.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <random>

namespace coopnav::models {

/// The splitmix64 finalizer of z + golden gamma: a bijective 64-bit mixer.
std::uint64_t splitmix64(std::uint64_t z);

/// Seed of the stream (scenario seed, robot id, stream id). See the file comment.
std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t robot, std::uint64_t stream);

/// Stream ids used by the simulator (documented here so every component agrees).
/// Monte Carlo runs use stream id (run << 8) | kind for the noise streams (run 0 = the nominal run).
namespace streams {
inline constexpr std::uint64_t kMotion = 1;            ///< random-walk motion of a robot (truth)
inline constexpr std::uint64_t kOdometryNoise = 2;     ///< eta_V, eta_omega of a robot
inline constexpr std::uint64_t kMeasurementNoise = 3;  ///< nu of the measurements a robot takes
inline constexpr std::uint64_t kMeasurementGraph = 4;  ///< random-graph decisions of an observer (truth)
inline constexpr std::uint64_t kInitialEstimate = 5;   ///< sampled initial estimate x_hat(0) of a robot
inline constexpr std::uint64_t kLandmark = 6;          ///< true landmark position around its published one
inline constexpr std::uint64_t noise_stream(std::uint64_t kind, std::uint64_t run) { return (run << 8) | kind; }
}  // namespace streams

class Rng {
public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}
  Rng(std::uint64_t seed, std::uint64_t robot, std::uint64_t stream) : engine_(mix_seed(seed, robot, stream)) {}

  /// Raw 64-bit output of the engine.
  std::uint64_t next_u64() { return engine_(); }
  /// Uniform on [0, 1) with 53 random bits.
  double uniform();
  /// Uniform on [a, b).
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  /// True with probability p (one uniform draw, always consumed).
  bool bernoulli(double p) { return uniform() < p; }
  /// Uniform integer in [0, n) (n > 0), by multiply-shift on 53 bits; one draw.
  std::uint64_t index(std::uint64_t n) { return static_cast<std::uint64_t>(uniform() * static_cast<double>(n)); }
  /// Standard normal by the Box-Muller transform. Draws come in pairs; the second is cached.
  double normal();
  /// Vector of independent N(0, sigma_i^2).
  Eigen::VectorXd normal(const Eigen::VectorXd& sigmas);
  /// Sample of N(0, cov) via the lower Cholesky factor (cov must be positive semi-definite; LDLT is used).
  Eigen::VectorXd gaussian(const Eigen::MatrixXd& cov);

private:
  std::mt19937_64 engine_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace coopnav::models
