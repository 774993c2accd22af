// The brute-force cross-covariance reference (common/graph/error_ledger.hpp) against the closed forms of Indelman
// et al. (IJRR 2012) section 3.1: the basic example's (19) and P_{b2 b1} = 0, and an update's posterior
// W P W^T + G R G^T over parents that share sources.
#include <gtest/gtest.h>

#include "coopnav/graph/error_ledger.hpp"
#include "coopnav/models/random.hpp"

using coopnav::graph::ErrorLedger;
using Eigen::MatrixXd;

namespace {

MatrixXd random_matrix(coopnav::models::Rng& rng, int r, int c) {
  MatrixXd M(r, c);
  for (int i = 0; i < r; ++i)
    for (int j = 0; j < c; ++j) M(i, j) = rng.normal();
  return M;
}
MatrixXd random_spd(coopnav::models::Rng& rng, int n) {
  const MatrixXd A = random_matrix(rng, n, n);
  return A * A.transpose() + 0.1 * MatrixXd::Identity(n, n);
}

}  // namespace

// Figure 1: robots I, II, III contribute a1, a2, a3; III is updated at a3 (15); then b1, b2, b3 follow by
// transitions (12)-(13) and (19) gives P_{b3 b2}.
TEST(ErrorLedger, BasicExampleOfSection31) {
  coopnav::models::Rng rng(21);
  const int n = 5, m = 4, p = 6;
  ErrorLedger g;
  const auto a1 = g.add_root(random_spd(rng, n)), a2 = g.add_root(random_spd(rng, n)), a3 = g.add_root(random_spd(rng, n));
  const MatrixXd K = random_matrix(rng, n, m), H1 = random_matrix(rng, m, n), H2 = random_matrix(rng, m, n),
                 H3 = random_matrix(rng, m, n), D = random_matrix(rng, m, p), R = random_spd(rng, p);
  const MatrixXd I = MatrixXd::Identity(n, n);
  const auto a3p = g.add_update({{a3, I - K * H3}, {a2, -K * H2}, {a1, -K * H1}}, {{-K * D, R}});
  const MatrixXd Phi1 = random_matrix(rng, n, n), Phi2 = random_matrix(rng, n, n), Phi3 = random_matrix(rng, n, n);
  const auto b1 = g.add_transition(a1, Phi1, random_spd(rng, n));
  const auto b2 = g.add_transition(a2, Phi2, random_spd(rng, n));
  const auto b3 = g.add_transition(a3p, Phi3, random_spd(rng, n));
  // (19)
  const MatrixXd P19 = Phi3 * ((I - K * H3) * g.covariance(a3, a2) - K * H2 * g.covariance(a2, a2) -
                               K * H1 * g.covariance(a1, a2)) *
                       Phi2.transpose();
  EXPECT_LT((g.covariance(b3, b2) - P19).norm(), 1e-12 * P19.norm());
  // "an equivalent expression for P_{b3 b1}, while P_{b2 b1} = 0"
  const MatrixXd P31 = Phi3 * ((I - K * H3) * g.covariance(a3, a1) - K * H2 * g.covariance(a2, a1) -
                               K * H1 * g.covariance(a1, a1)) *
                       Phi1.transpose();
  EXPECT_LT((g.covariance(b3, b1) - P31).norm(), 1e-12 * P31.norm());
  EXPECT_EQ(g.covariance(b2, b1).norm(), 0.0);
  EXPECT_LT((g.covariance(b2, b3) - g.covariance(b3, b2).transpose()).norm(), 1e-12 * P19.norm());
}

// A second update whose parents are correlated through the first: its posterior covariance is W P W^T + G R G^T
// with P the joint covariance of the parents (assembled from the ledger's pairwise terms).
TEST(ErrorLedger, PosteriorOfCorrelatedParents) {
  coopnav::models::Rng rng(5);
  const int n = 3, m = 2;
  ErrorLedger g;
  const auto x = g.add_root(random_spd(rng, n)), y = g.add_root(random_spd(rng, n));
  const MatrixXd K1 = random_matrix(rng, n, m), Hx = random_matrix(rng, m, n), Hy = random_matrix(rng, m, n);
  const auto y1 = g.add_update({{y, MatrixXd::Identity(n, n) - K1 * Hy}, {x, -K1 * Hx}}, {{-K1, 0.3 * MatrixXd::Identity(m, m)}});
  const auto x2 = g.add_transition(x, random_matrix(rng, n, n), 0.2 * MatrixXd::Identity(n, n));
  const auto y2 = g.add_transition(y1, random_matrix(rng, n, n), MatrixXd::Zero(n, n));
  const MatrixXd W1 = random_matrix(rng, n, n), W2 = random_matrix(rng, n, n), G = random_matrix(rng, n, m);
  const MatrixXd R = 0.5 * MatrixXd::Identity(m, m);
  const auto z = g.add_update({{x2, W1}, {y2, W2}}, {{G, R}});
  MatrixXd P(2 * n, 2 * n);
  P << g.covariance(x2, x2), g.covariance(x2, y2), g.covariance(y2, x2), g.covariance(y2, y2);
  MatrixXd W(n, 2 * n);
  W << W1, W2;
  const MatrixXd expected = W * P * W.transpose() + G * R * G.transpose();
  EXPECT_GT(g.covariance(x2, y2).norm(), 0.1);  // the parents are correlated
  EXPECT_LT((g.covariance(z, z) - expected).norm(), 1e-12 * expected.norm());
  EXPECT_THROW(g.add_transition(z, MatrixXd::Identity(n + 1, n + 1), MatrixXd::Zero(n + 1, n + 1)), std::invalid_argument);
}
