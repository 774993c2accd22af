// Deterministic RNG: fixed reference values (bit reproducibility), stream independence, and the sample
// statistics of our Box-Muller normal.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <set>

#include "coopnav/models/random.hpp"

using namespace coopnav::models;

TEST(Random, Splitmix64ReferenceValues) {
  // Reference: the splitmix64 generator (Vigna, prng.di.unimi.it/splitmix64.c) seeded with 0 outputs
  // 0xe220a8397b1dcdaf, 0x6e789e6aa1b965f4, ...; our splitmix64(z) is that generator's output for state z.
  EXPECT_EQ(splitmix64(0), 0xe220a8397b1dcdafULL);
  EXPECT_EQ(splitmix64(0x9e3779b97f4a7c15ULL), 0x6e789e6aa1b965f4ULL);
}

TEST(Random, Mt19937_64MatchesStandardReference) {
  // The C++ standard ([rand.predef]) fixes the 10000th output of a default-seeded mt19937_64.
  Rng rng(5489u);
  std::uint64_t v = 0;
  for (int i = 0; i < 10000; ++i) v = rng.next_u64();
  EXPECT_EQ(v, 9981545732273789042ULL);
}

TEST(Random, SameSeedSameSequenceBitForBit) {
  Rng a(123, 4, streams::kOdometryNoise), b(123, 4, streams::kOdometryNoise);
  for (int i = 0; i < 1000; ++i) {
    const double x = a.normal(), y = b.normal();
    EXPECT_EQ(std::memcmp(&x, &y, sizeof x), 0);
  }
}

TEST(Random, MixSeedSeparatesNearbyTriples) {
  std::set<std::uint64_t> seeds;
  for (std::uint64_t s = 0; s < 8; ++s)
    for (std::uint64_t r = 0; r < 8; ++r)
      for (std::uint64_t k = 0; k < 8; ++k) seeds.insert(mix_seed(s, r, k));
  EXPECT_EQ(seeds.size(), 512u);
  // Order matters: (robot, stream) = (1, 2) and (2, 1) are different streams.
  EXPECT_NE(mix_seed(1, 1, 2), mix_seed(1, 2, 1));
}

TEST(Random, UniformInUnitInterval) {
  Rng rng(77);
  double sum = 0.0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double u = rng.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
  }
  EXPECT_NEAR(sum / n, 0.5, 5.0 * std::sqrt(1.0 / 12.0 / n));
}

TEST(Random, NormalSampleStatistics) {
  Rng rng(2016);
  const int n = 400000;
  double s1 = 0, s2 = 0, s3 = 0, s4 = 0;
  int within1 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = rng.normal();
    s1 += x;
    s2 += x * x;
    s3 += x * x * x;
    s4 += x * x * x * x;
    within1 += std::abs(x) < 1.0;
  }
  const double mean = s1 / n, var = s2 / n - mean * mean;
  EXPECT_NEAR(mean, 0.0, 5.0 / std::sqrt(n));
  EXPECT_NEAR(var, 1.0, 5.0 * std::sqrt(2.0 / n));
  EXPECT_NEAR(s3 / n, 0.0, 5.0 * std::sqrt(15.0 / n));
  EXPECT_NEAR(s4 / n, 3.0, 5.0 * std::sqrt(96.0 / n));
  const double p1 = 0.682689492137086;  // P(|X| < 1)
  EXPECT_NEAR(static_cast<double>(within1) / n, p1, 5.0 * std::sqrt(p1 * (1 - p1) / n));
}

TEST(Random, GaussianMatchesCovariance) {
  Eigen::Matrix3d cov;
  cov << 2.0, 0.3, -0.4, 0.3, 1.0, 0.2, -0.4, 0.2, 0.5;
  Rng rng(31337);
  const int n = 200000;
  Eigen::Matrix3d sample = Eigen::Matrix3d::Zero();
  for (int i = 0; i < n; ++i) {
    const Eigen::VectorXd x = rng.gaussian(cov);
    sample += x * x.transpose();
  }
  sample /= n;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      EXPECT_NEAR(sample(i, j), cov(i, j), 5.0 * std::sqrt((cov(i, i) * cov(j, j) + cov(i, j) * cov(i, j)) / n))
          << i << "," << j;
}
