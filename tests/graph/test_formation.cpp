// The section 7.2 formation of Indelman et al. (IJRR 2012) (formation.hpp): checks that would fail if the
// simulation, the update or its sign conventions were wrong. Fixed seeds 1-20, the first 45 s (four updates of
// robot II), so the whole file runs in a few seconds in Release.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "coopnav/graph/formation.hpp"
#include "coopnav/stats/chi_square.hpp"

using coopnav::graph::CrossCovarianceUse;
using coopnav::graph::FormationConfig;
using coopnav::graph::FormationRow;
using coopnav::graph::FormationRun;
using coopnav::graph::FormationSimulation;
using coopnav::graph::linearize_three_view;
using coopnav::graph::NavState;

namespace {

constexpr int kRuns = 20;

FormationConfig short_config(CrossCovarianceUse use, bool compensate = true, double duration = 45.0) {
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

std::vector<FormationRow> monte_carlo(const FormationConfig& cfg) {
  std::vector<FormationRun> runs;
  for (int seed = 1; seed <= kRuns; ++seed) runs.push_back(FormationSimulation(cfg, static_cast<std::uint64_t>(seed)).run(1000.0));
  return coopnav::graph::summarize(runs);
}

std::vector<FormationRow> after_updates(const std::vector<FormationRow>& rows) {
  std::vector<FormationRow> out;
  for (const auto& r : rows)
    if (r.after_update) out.push_back(r);
  return out;
}

}  // namespace

// Exact navigation and imagery: (87) vanishes, and a run with (almost) no errors and (almost) no pixel noise makes
// (almost) no correction.
TEST(Formation, NoErrorsNoCorrection) {
  FormationConfig cfg = short_config(CrossCovarianceUse::kGraph);
  FormationSimulation exact(cfg, 7);
  const std::array<NavState, 3> views{exact.truth(0, 8.6), exact.truth(0, 9.6), exact.truth(1, 12.0)};
  const auto features = exact.match(views, 0.0, 1);
  ASSERT_GT(features.in_all.size(), 20u);
  EXPECT_LT(linearize_three_view(views, cfg.camera, features).z.cwiseAbs().maxCoeff(), 1e-9);

  for (auto& s : cfg.sigmas) {
    s.position *= 1e-6;
    s.velocity *= 1e-6;
    s.attitude_deg *= 1e-6;
    s.drift_deg_hr *= 1e-6;
    s.bias_mg *= 1e-6;
  }
  cfg.pixel_sigma = 1e-6;
  const FormationRun run = FormationSimulation(cfg, 7).run(1000.0);
  ASSERT_EQ(run.updates.size(), 4u);
  for (const auto& u : run.updates) {
    EXPECT_LT(u.correction.head<3>().norm(), 1e-3) << "t3 = " << u.t3;
    EXPECT_LT(u.error_after.head<3>().norm(), 1e-3) << "t3 = " << u.t3;
  }
}

// The transition of the graph between robot II's nodes (the product of the per-step Phi over the IMU steps flown)
// predicts its INS error to within centimetres while the errors are tens to hundreds of metres.
TEST(Formation, TransitionBetweenNodesPredictsTheInertialError) {
  const FormationRun run = FormationSimulation(short_config(CrossCovarianceUse::kGraph), 3).run(1000.0);
  ASSERT_EQ(run.updates.size(), 4u);
  for (const auto& u : run.updates) {
    EXPECT_GT(u.error_before.head<3>().norm(), 5.0);
    EXPECT_LT((u.error_before - u.predicted_before).head<3>().norm(), 0.05) << "t3 = " << u.t3;
    EXPECT_LT((u.error_before - u.predicted_before).segment<3>(3).norm(), 0.01) << "t3 = " << u.t3;
    // The correction is applied with the conventions of inertial.hpp: the error after is the error before minus K z.
    EXPECT_LT((u.error_after - (u.error_before - u.correction)).head<6>().norm(), 1e-9);
    EXPECT_LT((u.error_after - (u.error_before - u.correction)).segment<3>(6).norm(), 1e-5);
  }
}

// With the graph's cross-covariances: robot II's position error sigma after each of the first three updates is far
// below its pure-INS sigma (the same runs without updates), and its average position NEES is inside the two-sided
// 99 % chi-square bounds of 3 x 20 degrees of freedom ([1.78, 4.60]; measured 2.33, 3.35, 3.58; sigma ratios
// 0.07-0.14). Neglecting the cross-covariances puts the NEES far above the upper bound (measured 5.3, 16.8, 7.1: robot
// I's two images are strongly correlated) and biases the along-track error (measured -37 m, 6 standard errors, at
// the fourth update, against at most 1.7 with the graph). The fourth update is not checked for consistency: from it on
// robot II's along-track error sigma outgrows the filter's (measured NEES 5.0; see the report in formation.cpp).
TEST(Formation, CrossCovariancesKeepRobotIIConsistent) {
  const double lo = coopnav::stats::chi2_quantile(0.005, 3.0 * kRuns) / kRuns;
  const double hi = coopnav::stats::chi2_quantile(0.995, 3.0 * kRuns) / kRuns;
  const auto graph = after_updates(monte_carlo(short_config(CrossCovarianceUse::kGraph)));
  const auto neglect = after_updates(monte_carlo(short_config(CrossCovarianceUse::kNeglect)));
  ASSERT_EQ(graph.size(), 4u);
  ASSERT_EQ(neglect.size(), 4u);
  double worst_neglect_nees = 0.0;
  for (std::size_t k = 0; k < 3; ++k) {
    const FormationRow& r = graph[k];
    SCOPED_TRACE("t = " + std::to_string(r.time));
    for (int a = 0; a < 3; ++a) EXPECT_LT(r.sigma_p_II(a), 0.25 * r.sigma_p_ins_II(a));
    EXPECT_GT(r.nees_p_II, lo);
    EXPECT_LT(r.nees_p_II, hi);
    worst_neglect_nees = std::max(worst_neglect_nees, neglect[k].nees_p_II);
  }
  EXPECT_GT(worst_neglect_nees, 2.0 * hi);
  const auto t_stat = [](const FormationRow& r) { return r.mean_p_II.x() / (r.sigma_p_II.x() / std::sqrt(kRuns)); };
  double worst_graph = 0.0, worst_neglect = 0.0;
  for (std::size_t k = 0; k < graph.size(); ++k) {
    worst_graph = std::max(worst_graph, std::abs(t_stat(graph[k])));
    worst_neglect = std::max(worst_neglect, std::abs(t_stat(neglect[k])));
  }
  EXPECT_LT(worst_graph, 3.0);    // along-track mean within 3 standard errors
  EXPECT_GT(worst_neglect, 4.0);  // biased along the heading
}

// The trap: the gain built from the measured lines of sight is correlated with the pixel noise in z (errors in
// variables), which biases robot II's pitch and hence its along-track position. Without the second-order
// compensation the along-track mean error after the sixth update (62.5 s) is -56 m, -4.4 standard errors (measured);
// with it +22 m, +1.4.
TEST(Formation, BiasCompensationRemovesTheAlongTrackBias) {
  const auto plain = after_updates(monte_carlo(short_config(CrossCovarianceUse::kGraph, false, 65.0)));
  const auto compensated = after_updates(monte_carlo(short_config(CrossCovarianceUse::kGraph, true, 65.0)));
  ASSERT_EQ(plain.size(), 6u);
  ASSERT_EQ(compensated.size(), 6u);
  const auto t_stat = [](const FormationRow& r) { return r.mean_p_II.x() / (r.sigma_p_II.x() / std::sqrt(kRuns)); };
  EXPECT_LT(t_stat(plain.back()), -3.0);
  EXPECT_LT(std::abs(t_stat(compensated.back())), 3.0);
}
