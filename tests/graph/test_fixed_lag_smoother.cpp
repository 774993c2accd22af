// Section 7.3 of Indelman et al. (IJRR 2012): the fixed-lag centralized smoother (fixed_lag_smoother.hpp) against an
// independent brute-force joint EKF on the same linear numbers, and in the section 7.2 formation against the graph
// method (formation.hpp). Fixed seeds; each assertion fails if the smoother's bookkeeping or update were wrong.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <vector>

#include "coopnav/graph/fixed_lag_smoother.hpp"
#include "coopnav/graph/formation.hpp"

using coopnav::graph::CrossCovarianceUse;
using coopnav::graph::FixedLagSmoother;
using coopnav::graph::FormationConfig;
using coopnav::graph::FormationRun;
using coopnav::graph::FormationSimulation;
using coopnav::graph::Matrix15d;
using coopnav::graph::NavState;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

MatrixXd random_matrix(std::mt19937& g, int r, int c, double s) {
  std::normal_distribution<double> n(0.0, s);
  MatrixXd m(r, c);
  for (int i = 0; i < r; ++i)
    for (int j = 0; j < c; ++j) m(i, j) = n(g);
  return m;
}

Matrix15d random_phi(std::mt19937& g) { return Matrix15d::Identity() + random_matrix(g, 15, 15, 0.05); }

}  // namespace

// Brute force: with Q = 0 every block of the augmented state is a linear map of the initial 30-state X0 (robot r's
// current error = Phi_r(0, now) X0_r, a clone = Phi_r(0, its step) X0_r), so P = T P0 T^T, and the update is the
// textbook EKF on the dense H. The smoother gets the same per-step Phi one at a time (lazy propagation, cloning,
// marginalization of the oldest clone with window 2) and must reproduce K, P and dX.
TEST(FixedLagSmoother, EqualsBruteForceJointEkf) {
  std::mt19937 g(42);
  std::vector<Matrix15d> P0(2);
  for (auto& P : P0) {
    const MatrixXd A = random_matrix(g, 15, 15, 1.0);
    P = A * A.transpose() + Matrix15d::Identity();
  }
  FixedLagSmoother s({NavState{}, NavState{}}, P0, 2);
  std::array<Matrix15d, 2> total{Matrix15d::Identity(), Matrix15d::Identity()};
  struct Clone {
    int robot;
    long step;
    Matrix15d map;
  };
  std::vector<Clone> clones;
  for (long k = 1; k <= 12; ++k) {
    for (int r = 0; r < 2; ++r) {
      const Matrix15d Phi = random_phi(g);
      s.propagate(r, Phi, NavState{});
      total[static_cast<std::size_t>(r)] = Phi * total[static_cast<std::size_t>(r)];
    }
    if (k % 3 == 0) {  // robot 0 images at 3, 6, 9, 12: the window of 2 keeps 9, 12
      s.clone(0, k);
      clones.push_back({0, k, total[0]});
    }
    if (k == 7) {
      s.clone(1, k);
      clones.push_back({1, k, total[1]});
    }
  }
  ASSERT_EQ(s.clones(0), 2);
  ASSERT_EQ(s.clones(1), 1);
  EXPECT_THROW(s.clone_block(0, 6), std::out_of_range);  // marginalized: outside the lag
  EXPECT_THROW(s.clone_block(1, 8), std::out_of_range);  // never taken
  // The expected block order: current 0, current 1, then the surviving clones in the order taken (7@1, 9@0, 12@0).
  std::vector<std::pair<int, Matrix15d>> map{{0, total[0]}, {1, total[1]}};
  for (const Clone& c : clones)
    if (!(c.robot == 0 && c.step < 9)) map.push_back({c.robot, c.map});
  const auto n = static_cast<Eigen::Index>(map.size());
  ASSERT_EQ(static_cast<Eigen::Index>(s.blocks().size()), n);
  MatrixXd T = MatrixXd::Zero(15 * n, 30), P0all = MatrixXd::Zero(30, 30);
  P0all.topLeftCorner(15, 15) = P0[0];
  P0all.bottomRightCorner(15, 15) = P0[1];
  for (Eigen::Index b = 0; b < n; ++b) T.block(15 * b, 15 * map[static_cast<std::size_t>(b)].first, 15, 15) = map[static_cast<std::size_t>(b)].second;
  const MatrixXd P = T * P0all * T.transpose();
  const double scale = P.cwiseAbs().maxCoeff();
  ASSERT_LT((s.covariance() - P).cwiseAbs().maxCoeff(), 1e-10 * scale);

  // A measurement touching robot 0's clones at 9 and 12 and robot 1's current state (the three-view pattern).
  const int m = 7;
  const std::vector<FixedLagSmoother::Term> terms{{s.clone_block(0, 9), random_matrix(g, m, 15, 1.0)},
                                                  {s.clone_block(0, 12), random_matrix(g, m, 15, 1.0)},
                                                  {s.current_block(1), random_matrix(g, m, 15, 1.0)}};
  const MatrixXd D = random_matrix(g, m, 12, 1.0);
  const MatrixXd DRDt = 0.3 * D * D.transpose();
  const VectorXd z = random_matrix(g, m, 1, 5.0);
  MatrixXd H = MatrixXd::Zero(m, 15 * n);
  for (const auto& t : terms) H.middleCols(15 * t.block, 15) += t.H;
  const MatrixXd S = H * P * H.transpose() + DRDt;
  const MatrixXd K = P * H.transpose() * S.inverse();
  const MatrixXd I = MatrixXd::Identity(15 * n, 15 * n);
  const MatrixXd P_post = (I - K * H) * P * (I - K * H).transpose() + K * DRDt * K.transpose();  // Joseph form
  const VectorXd dX = s.update(z, terms, DRDt);
  EXPECT_LT((s.last_gain() - K).cwiseAbs().maxCoeff(), 1e-8 * K.cwiseAbs().maxCoeff());
  EXPECT_LT((dX - K * z).cwiseAbs().maxCoeff(), 1e-8 * (K * z).cwiseAbs().maxCoeff());
  EXPECT_LT((s.covariance() - P_post).cwiseAbs().maxCoeff(), 1e-8 * scale);
  // Both robots are corrected (robot 0 only through its correlation with the clones): its part of dX is not zero,
  // and every block's solution moved by its own part of dX.
  EXPECT_GT(dX.segment<15>(0).norm(), 1e-3 * dX.norm());
  for (Eigen::Index b = 0; b < n; ++b) {
    const NavState expect = FixedLagSmoother::corrected(NavState{}, dX.segment<15>(15 * b));
    EXPECT_LT((s.blocks()[static_cast<std::size_t>(b)].nav.p - expect.p).norm(), 1e-12);
    EXPECT_LT((s.blocks()[static_cast<std::size_t>(b)].nav.bias - expect.bias).norm(), 1e-12);
  }
}

namespace {

FormationConfig formation_config(CrossCovarianceUse use, bool compensate, double duration) {
  FormationConfig cfg;
  cfg.duration = duration;
  std::vector<coopnav::graph::ThreeViewEvent> events;
  for (const auto& e : cfg.schedule)
    if (e.t3 <= cfg.duration) events.push_back(e);
  cfg.schedule = events;
  cfg.cross = use;
  cfg.bias_compensation = compensate;
  return cfg;
}

}  // namespace

// At robot II's first update robot I and robot II are still independent, so (76)-(78) for robot II alone IS the
// optimal gain's robot II rows: without the bias compensation (whose linearization points differ by design) the
// graph method and the smoother must give robot II the same correction and covariance, while only the smoother
// corrects robot I.
TEST(FixedLagSmoother, FirstUpdateMatchesGraphForRobotII) {
  for (std::uint64_t seed : {3u, 11u}) {
    const FormationRun g = FormationSimulation(formation_config(CrossCovarianceUse::kGraph, false, 12.5), seed).run(1000.0);
    const FormationRun s = FormationSimulation(formation_config(CrossCovarianceUse::kFixedLagSmoother, false, 12.5), seed).run(1000.0);
    ASSERT_EQ(g.updates.size(), 1u);
    ASSERT_EQ(s.updates.size(), 1u);
    const auto& gu = g.updates[0];
    const auto& su = s.updates[0];
    EXPECT_GT(su.correction.head<3>().norm(), 10.0);  // robot II's 100 m errors are corrected by metres, not noise
    EXPECT_LT((gu.correction - su.correction).head<3>().norm(), 1e-6 * su.correction.head<3>().norm());
    EXPECT_LT((gu.error_after - su.error_after).head<6>().norm(), 1e-5);
    ASSERT_EQ(g.samples.size(), s.samples.size());
    const auto& gp = g.samples.back().P[1];
    const auto& sp = s.samples.back().P[1];
    EXPECT_LT((gp - sp).cwiseAbs().maxCoeff(), 1e-7 * gp.cwiseAbs().maxCoeff());
    EXPECT_EQ(gu.correction_I, coopnav::graph::Vector15d::Zero());  // the graph never updates robot I
    EXPECT_GT(su.correction_I.head<3>().norm(), 0.0);
  }
}

// A lag too short for the schedule is an error, not a silent approximation (section 7.3: w must be known a priori).
// The first event needs robot I's clones at 8.6 s and 9.6 s; with w = 1 only 9.6 s is kept.
TEST(FixedLagSmoother, WindowTooShortThrows) {
  FormationConfig cfg = formation_config(CrossCovarianceUse::kFixedLagSmoother, true, 12.5);
  cfg.smoother_window = 1;
  EXPECT_THROW(FormationSimulation(cfg, 1).run(1000.0), std::out_of_range);
  cfg.smoother_window = 2;
  EXPECT_NO_THROW(FormationSimulation(cfg, 1).run(1000.0));
}

namespace {

struct MonteCarlo {
  std::vector<coopnav::graph::FormationRow> after;  ///< the rows just after each update
  std::vector<double> reduction_I, reduction_II;    ///< per update: mean over runs of the fractional drop of tr P (p, v)
  std::vector<double> correction_I, correction_II;  ///< per update: RMS over runs of the position correction (m)
};

MonteCarlo monte_carlo(CrossCovarianceUse use) {
  const FormationConfig cfg = formation_config(use, true, 100.0);
  std::vector<FormationRun> runs;
  for (int seed = 1; seed <= 20; ++seed) runs.push_back(FormationSimulation(cfg, static_cast<std::uint64_t>(seed)).run(1000.0));
  MonteCarlo out;
  for (const auto& row : coopnav::graph::summarize(runs))
    if (row.after_update) out.after.push_back(row);
  const auto& samples = runs.front().samples;
  for (std::size_t k = 1; k < samples.size(); ++k) {
    if (!samples[k].after_update) continue;
    double fI = 0.0, fII = 0.0;
    for (const FormationRun& r : runs) {
      const auto drop = [&](int robot) {
        const auto i = static_cast<std::size_t>(robot);
        const double before = r.samples[k - 1].P[i].topLeftCorner<6, 6>().trace(), after = r.samples[k].P[i].topLeftCorner<6, 6>().trace();
        return (before - after) / before;
      };
      fI += drop(0) / static_cast<double>(runs.size());
      fII += drop(1) / static_cast<double>(runs.size());
    }
    out.reduction_I.push_back(fI);
    out.reduction_II.push_back(fII);
  }
  for (std::size_t u = 0; u < runs.front().updates.size(); ++u) {
    double cI = 0.0, cII = 0.0;
    for (const FormationRun& r : runs) {
      cI += r.updates[u].correction_I.head<3>().squaredNorm() / static_cast<double>(runs.size());
      cII += r.updates[u].correction.head<3>().squaredNorm() / static_cast<double>(runs.size());
    }
    out.correction_I.push_back(std::sqrt(cI));
    out.correction_II.push_back(std::sqrt(cII));
  }
  return out;
}

}  // namespace

// Seeds 1-20, the nine updates of the 100 s schedule (about 3 s in Release). Measured (docs/formation.md, section
// 7.3): from the second update on the smoother's robot II horizontal position sigma over runs is 0.35-0.72 of the
// graph method's (the graph's gain (76)-(78) is the optimal one only while robot I and II are uncorrelated, i.e. at
// the first update, where the two agree, and it never corrects robot I, whose errors re-enter every later
// measurement), and its robot II position NEES is lower at every later update. Robot I: the graph leaves its
// covariance alone; the smoother shrinks robot I's position/velocity variance trace at every update, by 1.2-11.7 %.
// The innovation goes "mainly to robot II" (section 7.3) only while robot II is much worse: the RMS position
// correction of robot I is 1 % of robot II's at the first update, 13 % at the second, 29 % at the third, and about
// equal from the fifth on (by then robot I's own INS has drifted to robot II's level and a three-view measurement
// observes only their relative error). The asserted bounds: ratio < 0.8, trace drop in (0, 0.15), correction ratio
// < 0.2 at the first two updates.
TEST(FixedLagSmoother, BeatsGraphForRobotIIAndUpdatesRobotIMarginally) {
  const MonteCarlo g = monte_carlo(CrossCovarianceUse::kGraph);
  const MonteCarlo s = monte_carlo(CrossCovarianceUse::kFixedLagSmoother);
  ASSERT_EQ(g.after.size(), 9u);
  ASSERT_EQ(s.after.size(), 9u);
  for (std::size_t u = 0; u < 9; ++u) {
    const double hg = g.after[u].sigma_p_II.head<2>().norm(), hs = s.after[u].sigma_p_II.head<2>().norm();
    std::printf("update %zu t=%.1f: horizontal sigma II graph %.1f smoother %.1f (ratio %.2f); NEES II %.2f / %.2f; "
                "tr P drop robot I %.4f / %.4f, robot II %.4f / %.4f; smoother RMS position correction I %.2f II %.2f m\n",
                u + 1, g.after[u].time, hg, hs, hs / hg, g.after[u].nees_p_II, s.after[u].nees_p_II, g.reduction_I[u], s.reduction_I[u],
                g.reduction_II[u], s.reduction_II[u], s.correction_I[u], s.correction_II[u]);
    EXPECT_EQ(g.reduction_I[u], 0.0);
    EXPECT_GT(s.reduction_I[u], 0.0);
    EXPECT_LT(s.reduction_I[u], 0.15);
    if (u < 2) {
      EXPECT_LT(s.correction_I[u], 0.2 * s.correction_II[u]);
    }
    if (u == 0) continue;
    EXPECT_LT(hs, 0.8 * hg);
    EXPECT_LT(s.after[u].nees_p_II, g.after[u].nees_p_II);
  }
}
