// Validation on unseen data and the odometry noise fit (noise_fit.hpp, mrclam_validation.hpp):
//  * the options' errors name the option (bad, empty, overlapping windows, NaN);
//  * the truncated chi-square mean against its closed form for 2 dof;
//  * centralized_consistency runs the filter the team runner runs (same rejections, same RMSE), and on a simulated
//    team whose model is right its NIS and NEES are at their targets;
//  * on a simulated team whose true odometry noise is a known factor k times the filter's model, the fitted scale
//    recovers k (NIS and NEES);
//  * on dataset 6, the training estimate and fit do not change when the data after the training window are
//    corrupted or cut off, and do change when data inside it are (so the comparison can see a leak).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "coopnav/datasets/mrclam_config.hpp"
#include "coopnav/datasets/mrclam_validation.hpp"
#include "coopnav/datasets/noise_fit.hpp"
#include "coopnav/io/scenario.hpp"
#include "coopnav/protocol/team_runner.hpp"
#include "coopnav/sim/simulator.hpp"
#include "mrclam_test_data.hpp"

using namespace coopnav;
using namespace coopnav::datasets;

namespace {

// Three unicycles measuring each other (range-bearing) and two known landmarks, every 2 s (robots) and 3 s
// (landmarks): the readings are sparse enough that the odometry noise shapes S between them. Values are our choice.
const char* kScenario = R"(
name: noise_fit
seed: 17
dt: 0.1
duration: 600
initial_estimate: truth
robots:
  - id: 1
    initial_pose: {x: 0.0, y: 0.0, heading_deg: 0}
    initial_sigma: {x: 0.02, y: 0.02, heading_deg: 1}
    motion: {type: constant, speed: 0.3, turn_rate_deg: 5}
    odometry_noise: {speed_fraction: 0.05, speed_abs: 0.01, turn_rate_deg: 2.0}
    measurement_noise:
      range_bearing: {range: 0.02, bearing_deg: 0.5}
      known_landmark: {range: 0.02, bearing_deg: 0.5}
  - id: 2
    initial_pose: {x: 3.0, y: 1.0, heading_deg: 90}
    initial_sigma: {x: 0.02, y: 0.02, heading_deg: 1}
    motion: {type: constant, speed: 0.25, turn_rate_deg: -4}
    odometry_noise: {speed_fraction: 0.05, speed_abs: 0.01, turn_rate_deg: 2.0}
    measurement_noise:
      range_bearing: {range: 0.02, bearing_deg: 0.5}
      known_landmark: {range: 0.02, bearing_deg: 0.5}
  - id: 3
    initial_pose: {x: -2.0, y: 3.0, heading_deg: -45}
    initial_sigma: {x: 0.02, y: 0.02, heading_deg: 1}
    motion: {type: constant, speed: 0.35, turn_rate_deg: 6}
    odometry_noise: {speed_fraction: 0.05, speed_abs: 0.01, turn_rate_deg: 2.0}
    measurement_noise:
      range_bearing: {range: 0.02, bearing_deg: 0.5}
      known_landmark: {range: 0.02, bearing_deg: 0.5}
landmarks:
  - {id: 101, x: 6.0, y: 0.0, sigma: 0.0}
  - {id: 102, x: -6.0, y: 4.0, sigma: 0.0}
schedule:
  - {observer: 1, target: 2, kind: range_bearing, from: 1, period: 2.0}
  - {observer: 2, target: 3, kind: range_bearing, from: 1.3, period: 2.0}
  - {observer: 3, target: 1, kind: range_bearing, from: 1.6, period: 2.0}
  - {observer: 1, kind: known_landmark, targets: [101], from: 2, period: 3.0}
  - {observer: 2, kind: known_landmark, targets: [102], from: 2.5, period: 3.0}
)";

/// The simulated team with the true odometry noise `k` times the scenario's (and the readings' noise `k_z` times),
/// and the filter's Q and R the scenario's.
data::RunInput simulated_team(double k, std::uint64_t run, bool gate, double k_z = 1.0) {
  io::Scenario s = io::parse_scenario(kScenario, "noise_fit");
  for (auto& r : s.robots) {
    r.odometry_noise.speed_fraction *= k;
    r.odometry_noise.speed_abs *= k;
    r.odometry_noise.turn_rate_sigma *= k;
    for (auto& [kind, sigma] : r.sensor_noise) sigma *= k_z;
  }
  const sim::Simulator sim(s);
  data::RunInput in = protocol::simulated_run(sim, run);
  scale_odometry_noise(in, 1.0 / k);
  scale_measurement_noise(in, 1.0 / k_z);
  in.team.gate = {gate, 0.997};
  return in;
}

/// chi2_2 threshold of 0.997 over the threshold of the kept probability at c: must be c^2.
double stats_threshold_ratio(double c) {
  const double p = gate_probability_kept(0.997, 2, c);
  return -std::log(1.0 - 0.997) / -std::log(1.0 - p);  // chi2_2 quantile: -2 ln(1 - p)
}

template <class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST(NoiseFit, WindowOptionErrorsNameTheOption) {
  const TimeWindow w = parse_time_window("15.5, 400", "--train");
  EXPECT_DOUBLE_EQ(w.start, 15.5);
  EXPECT_DOUBLE_EQ(w.end, 400.0);
  for (const char* bad : {"", "100", "1,2,3", "a,5", "5,b", "nan,100", "10,NaN", "0,inf", "50,50", "60,10", "5x,10"}) {
    SCOPED_TRACE(bad);
    const std::string e = error_of([&] { parse_time_window(bad, "--train"); });
    EXPECT_EQ(e.rfind("--train: ", 0), 0u) << e;
  }
  EXPECT_NE(error_of([] { parse_time_window("50,50", "--test"); }).find("empty"), std::string::npos);
  EXPECT_NE(error_of([] { parse_time_window("nan,100", "--test"); }).find("finite"), std::string::npos);

  const TimeWindow data{10.0, 100.0};
  EXPECT_NO_THROW(validate_split({{10, 50}, {50, 100}}, data));
  EXPECT_NO_THROW(validate_split({{60, 100}, {10, 40}}, data));  // test before train is fine
  const std::string overlap = error_of([&] { validate_split({{10, 60}, {50, 100}}, data); });
  EXPECT_EQ(overlap.rfind("--test: ", 0), 0u) << overlap;
  EXPECT_NE(overlap.find("overlaps --train"), std::string::npos) << overlap;
  EXPECT_EQ(error_of([&] { validate_split({{10, 50}, {20, 30}}, data); }).rfind("--test: ", 0), 0u);  // inside
  EXPECT_EQ(error_of([&] { validate_split({{5, 50}, {50, 100}}, data); }).rfind("--train: ", 0), 0u);  // outside
  EXPECT_EQ(error_of([&] { validate_split({{10, 50}, {50, 101}}, data); }).rfind("--test: ", 0), 0u);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(error_of([&] { validate_split({{nan, 50}, {50, 100}}, data); }).rfind("--train: ", 0), 0u);
  EXPECT_EQ(error_of([&] { validate_split({{10, 50}, {60, 60}}, data); }).rfind("--test: ", 0), 0u);
  EXPECT_EQ(error_of([] { parse_noise_model("pink", "--model"); }).rfind("--model: ", 0), 0u);
  EXPECT_EQ(parse_noise_model("nees", "--model"), NoiseModelKind::kNees);

  ScaleFitOptions o;
  o.min_scale = 2.0;
  o.max_scale = 1.0;
  EXPECT_THROW(fit_scale([](double) { return Consistency{}; }, o), std::invalid_argument);
  o.min_scale = nan;
  EXPECT_THROW(fit_scale([](double) { return Consistency{}; }, o), std::invalid_argument);
}

TEST(NoiseFit, TruncatedChiSquareMeanMatchesTheClosedFormFor2Dof) {
  // chi2_2 is exponential with mean 2: E[X | X <= g] = 2 - g e^{-g/2} / (1 - e^{-g/2}), g = -2 ln(1 - p).
  for (double p : {0.5, 0.9, 0.997}) {
    const double g = -2.0 * std::log(1.0 - p);
    const double expected = 2.0 - g * std::exp(-g / 2) / (1.0 - std::exp(-g / 2));
    EXPECT_NEAR(truncated_chi2_mean(2, p), expected, 1e-9) << p;
  }
  EXPECT_NEAR(truncated_chi2_mean(3, 1.0 - 1e-15), 3.0, 1e-6);  // no truncation: the mean
}

TEST(NoiseFit, ConsistencyRunIsTheCentralizedFilterAndConsistentWhenTheModelIsRight) {
  const data::RunInput in = simulated_team(1.0, 1, true);
  const Consistency c = centralized_consistency(in);
  // The same filter as the team runner's centralized run: same rejections, same per-robot RMSE.
  const auto figures = evaluate_algorithms(in, {protocol::algorithm("centralized")});
  ASSERT_EQ(figures.size(), 1u);
  EXPECT_EQ(c.rejected, figures[0].gate_rejections);
  ASSERT_EQ(c.position_rmse.size(), figures[0].robots.size());
  for (std::size_t i = 0; i < c.position_rmse.size(); ++i) {
    EXPECT_NEAR(c.position_rmse[i], figures[0].robots[i].position_rmse, 1e-9);
  }
  long readings = 0;
  for (const auto& s : in.steps) readings += static_cast<long>(s.measurements.size());
  EXPECT_EQ(c.accepted + c.rejected, readings);
  EXPECT_GT(c.accepted_landmark, 300);
  EXPECT_GT(c.accepted_robot, 800);
  // Model right: mean NIS at its truncated chi2_2 mean, NEES near 3 (one run: a few percent of sampling spread).
  EXPECT_NEAR(c.nis_target, truncated_chi2_mean(2, 0.997), 1e-12);
  EXPECT_NEAR(c.mean_nis / c.nis_target, 1.0, 0.08) << c.mean_nis;
  EXPECT_NEAR(c.anees / 3.0, 1.0, 0.25) << c.anees;
  // And a model 3x too small is visibly over-confident in both.
  data::RunInput small = in;
  scale_odometry_noise(small, 1.0 / 3.0);
  const Consistency s = centralized_consistency(small);
  EXPECT_GT(s.mean_nis, 1.5 * c.mean_nis);  // 3.7 against 1.95 here
  EXPECT_GT(s.anees, 2.0 * c.anees);
}

TEST(NoiseFit, FittedScaleRecoversTheTrueOdometryNoiseFactorInTheSimulator) {
  // True odometry noise k times what the filter is told; the fit on that run must give c = k. Tolerance: 15 %
  // (one 600 s run; NIS also contains the range/bearing noise, which dilutes its sensitivity to Q).
  for (double k : {0.5, 2.5}) {
    for (FitTarget target : {FitTarget::kNis, FitTarget::kNees}) {
      SCOPED_TRACE(std::string(to_string(target)) + " k = " + std::to_string(k));
      const data::RunInput in = simulated_team(k, 2, true);
      ScaleFitOptions o;
      o.target = target;
      const ScaleFit f = fit_noise_scale(in, o);
      EXPECT_TRUE(f.bracketed);
      EXPECT_NEAR(f.scale / k, 1.0, 0.15) << "c = " << f.scale << " after " << f.evaluations.size() << " runs";
      EXPECT_NEAR(statistic(f.at_scale, target) / f.target, 1.0, 0.02);
      EXPECT_LE(f.evaluations.size(), 12u);
      std::printf("%s k = %g: c = %.4f after %zu runs\n", to_string(target), k, f.scale, f.evaluations.size());
    }
  }
}

TEST(NoiseFit, FittedInflationRecoversACommonNoiseFactorInTheSimulator) {
  // Odometry and reading noise both k times what the filter is told; c scaling Q and R together must give k.
  for (double k : {0.5, 3.0}) {
    for (FitTarget target : {FitTarget::kNis, FitTarget::kNees}) {
      SCOPED_TRACE(std::string(to_string(target)) + " k = " + std::to_string(k));
      const data::RunInput in = simulated_team(k, 3, true, k);
      ScaleFitOptions o;
      o.target = target;
      o.measurements = true;
      const ScaleFit f = fit_noise_scale(in, o);
      EXPECT_TRUE(f.bracketed);
      EXPECT_NEAR(f.scale / k, 1.0, 0.15) << "c = " << f.scale << " after " << f.evaluations.size() << " runs";
      std::printf("%s k = %g (Q and R): c = %.4f after %zu runs\n", to_string(target), k, f.scale,
                  f.evaluations.size());
      // Q only cannot do it when the readings are too: the same search on Q alone lands elsewhere.
      o.measurements = false;
      const ScaleFit q_only = fit_noise_scale(in, o);
      EXPECT_GT(std::abs(std::log(q_only.scale / k)), std::abs(std::log(f.scale / k)));
    }
  }
}

TEST(NoiseFit, InflationWithTheKeptGateChangesOnlyTheCovariance) {
  // Q, R and P(0) times c^2 with the gate's threshold divided by c^2: the same readings are rejected, the estimates
  // are the same, NEES and NIS are divided by c^2. With the gate probability unchanged more readings pass.
  const double c = 3.0;
  data::RunInput in = simulated_team(1.0, 4, true);
  scale_odometry_noise(in, 1.0 / 3.0);  // over-confident, so the gate rejects some readings
  const Consistency base = centralized_consistency(in);
  ASSERT_GT(base.rejected, 20);
  EXPECT_NEAR(stats_threshold_ratio(c), c * c, 1e-9);
  data::RunInput inflated = in;
  scale_odometry_noise(inflated, c);
  scale_measurement_noise(inflated, c);
  for (auto& r : inflated.robots) r.P0 *= c * c;
  data::RunInput wide = inflated;
  inflated.team.gate.probability = gate_probability_kept(in.team.gate.probability, 2, c);
  const Consistency kept = centralized_consistency(inflated);
  EXPECT_EQ(kept.rejected, base.rejected);
  EXPECT_NEAR(kept.mean_nis * c * c, base.mean_nis, 1e-9 * base.mean_nis);
  EXPECT_NEAR(kept.anees * c * c, base.anees, 1e-9 * base.anees);
  ASSERT_EQ(kept.position_rmse.size(), base.position_rmse.size());
  for (std::size_t i = 0; i < base.position_rmse.size(); ++i) {
    EXPECT_NEAR(kept.position_rmse[i], base.position_rmse[i], 1e-9);
  }
  EXPECT_LT(centralized_consistency(wide).rejected, base.rejected / 2);
}

TEST(NoiseFit, TargetOutsideTheBracketIsReported) {
  const data::RunInput in = simulated_team(2.5, 2, true);
  ScaleFitOptions o;
  o.min_scale = 0.25;
  o.max_scale = 0.5;  // the true factor is 2.5: NIS stays too large over the whole bracket
  const ScaleFit f = fit_noise_scale(in, o);
  EXPECT_FALSE(f.bracketed);
  EXPECT_DOUBLE_EQ(f.scale, 0.5);
  EXPECT_GT(f.at_scale.mean_nis, f.target);
}

TEST(NoiseFit, TrainingEstimateDoesNotSeeTheHeldOutData) {
  COOPNAV_REQUIRE_MRCLAM6(d);
  const TimeWindow train{20.0, 80.0};
  MrclamOptions replay;
  NoiseEstimationOptions est;
  auto fit = [&](const Dataset& data) { return fit_noise_model(data, train, NoiseModelKind::kNis, replay, est); };
  const NoiseModel reference = fit(*d);
  ASSERT_TRUE(reference.fit.bracketed);

  // Corrupt every value after the training window (+ the 0.1 s within which the bracketing ground-truth sample
  // lies) and, separately, cut the data off there.
  const double origin = d->time_origin(), cut = origin + train.end + est.max_truth_gap;
  Dataset corrupted = *d, truncated = *d;
  for (auto& [id, r] : corrupted.robots) {
    for (auto& o : r.odometry) {
      if (o.t > cut) o = {o.t, o.v * 3 + 0.2, -o.omega + 0.5};
    }
    for (auto& m : r.measurements) {
      if (m.t > cut) {
        m.range = m.range * 0.5 + 1.0;
        m.bearing = -m.bearing;
      }
    }
    for (auto& p : r.groundtruth) {
      if (p.t > cut) p = {p.t, p.x + 5.0, -p.y, p.theta + 1.0};
    }
  }
  for (auto& [id, r] : truncated.robots) {
    auto keep = [&](auto& v) {
      v.erase(std::remove_if(v.begin(), v.end(), [&](const auto& x) { return x.t > cut + 1.0; }), v.end());
    };
    keep(r.odometry);
    keep(r.measurements);
    keep(r.groundtruth);
  }
  for (const Dataset* other : {&corrupted, &truncated}) {
    const NoiseModel m = fit(*other);
    EXPECT_EQ(m.scale, reference.scale);
    EXPECT_EQ(m.noise.odometry.v_abs, reference.noise.odometry.v_abs);
    EXPECT_EQ(m.noise.odometry.v_fraction, reference.noise.odometry.v_fraction);
    EXPECT_EQ(m.noise.odometry.omega_abs, reference.noise.odometry.omega_abs);
    EXPECT_EQ(m.noise.odometry.omega_fraction, reference.noise.odometry.omega_fraction);
    EXPECT_EQ(m.noise.range_sigma, reference.noise.range_sigma);
    EXPECT_EQ(m.noise.bearing_sigma, reference.noise.bearing_sigma);
    EXPECT_EQ(m.fit.evaluations, reference.fit.evaluations);
  }
  // The same corruption inside the training window changes the estimate: the comparison above can see a leak.
  Dataset leaked = *d;
  for (auto& [id, r] : leaked.robots) {
    for (auto& m : r.measurements) {
      if (m.t > origin + 60.0) m.range = m.range * 0.5 + 1.0;
    }
  }
  const NoiseModel l = fit(leaked);
  EXPECT_NE(l.noise.range_sigma, reference.noise.range_sigma);
  EXPECT_NE(l.scale, reference.scale);
}

TEST(NoiseFit, DefaultSplitHalvesTheDefaultWindow) {
  COOPNAV_REQUIRE_MRCLAM6(d);
  const TimeSplit s = default_split(*d, MrclamOptions{});
  const MrclamWindow w = mrclam_window(*d, MrclamOptions{});
  EXPECT_DOUBLE_EQ(s.train.start, w.start);
  EXPECT_DOUBLE_EQ(s.test.end, w.time_of(w.steps));
  EXPECT_DOUBLE_EQ(s.train.end, s.test.start);
  EXPECT_NEAR(s.train.duration(), s.test.duration(), 1e-9);
  EXPECT_NO_THROW(validate_split(s, {s.train.start, s.test.end}));
}
