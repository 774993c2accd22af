// The replay's config file (mrclam_config.hpp) and the robust statistics of the noise estimation.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "coopnav/datasets/mrclam_config.hpp"
#include "coopnav/datasets/mrclam_noise.hpp"
#include "coopnav/models/random.hpp"
#include "mrclam_test_data.hpp"

using namespace coopnav::datasets;

namespace {

const std::string kNoise =
    "noise:\n"
    "  odometry:\n"
    "    v_abs: 0.01\n"
    "    v_fraction: 0.2\n"
    "    omega_abs_deg: 3\n"
    "    omega_fraction: 0.1\n"
    "  range: 0.1\n"
    "  bearing_deg: 2\n";

std::string error_of(const std::string& yaml) {
  try {
    parse_mrclam_config(yaml, "t.yaml");
  } catch (const coopnav::io::ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST(MrclamConfig, TheCommittedConfigLoads) {
  const auto c = load_mrclam_config(std::string(COOPNAV_SOURCE_DIR) + "/configs/mrclam/dataset6.yaml");
  EXPECT_EQ(c.dataset, "MRCLAM_Dataset6");
  EXPECT_GT(c.options.noise.odometry.v_abs, 0.0);
  EXPECT_GT(c.options.noise.odometry.omega_abs, 0.0);
  EXPECT_GT(c.options.noise.range_sigma, 0.0);
  EXPECT_GT(c.options.noise.bearing_sigma, 0.0);
  EXPECT_TRUE(c.options.gate.enabled);
  EXPECT_TRUE(c.options.gate.recovery.enabled);  // on for MRCLAM replays
  EXPECT_TRUE(c.options.ci.gate.recovery.enabled);
  EXPECT_DOUBLE_EQ(c.options.dt, 0.02);
}

TEST(MrclamConfig, GateRecoveryValuesAndUnits) {
  const auto c = parse_mrclam_config(kNoise + "replay:\n  gate:\n    recovery: {enabled: false, after_s: 2.5, "
                                              "min_rejections: 3, position_sigma_max: 0.4, heading_sigma_max_deg: 45}\n",
                                     "t.yaml");
  const auto& r = c.options.gate.recovery;
  EXPECT_FALSE(r.enabled);
  EXPECT_DOUBLE_EQ(r.after_s, 2.5);
  EXPECT_EQ(r.min_rejections, 3);
  EXPECT_DOUBLE_EQ(r.position_sigma_max, 0.4);
  EXPECT_DOUBLE_EQ(r.heading_sigma_max, M_PI / 4);
  EXPECT_DOUBLE_EQ(c.options.ci.gate.recovery.after_s, 2.5);  // CI gets the same gate
  // Without a config, a replay's gate has the rule on as well (MrclamOptions).
  EXPECT_TRUE(MrclamOptions{}.gate.recovery.enabled);
}

TEST(MrclamConfig, ValuesAndUnits) {
  const auto c = parse_mrclam_config(kNoise +
                                         "replay:\n  dt: 0.05\n  start: 60\n  duration: 30\n  with_landmarks: false\n"
                                         "  odometry_delay_s: 0.2\n  compensate_observer_motion: false\n"
                                         "  robots: [3, 1]\n  initial_sigma: {x: 0.1, y: 0.2, heading_deg: 5}\n"
                                         "  gate: {enabled: false, probability: 0.99}\n  ci: {weight: 0.4, criterion: determinant, relative_update: joint_bound}\n",
                                     "t.yaml");
  const auto& o = c.options;
  EXPECT_DOUBLE_EQ(o.noise.odometry.omega_abs, 3 * M_PI / 180);
  EXPECT_DOUBLE_EQ(o.noise.bearing_sigma, 2 * M_PI / 180);
  EXPECT_DOUBLE_EQ(o.noise.odometry.v_sigma(1.0), std::hypot(0.01, 0.2));
  EXPECT_DOUBLE_EQ(o.dt, 0.05);
  EXPECT_DOUBLE_EQ(*o.start, 60.0);
  EXPECT_DOUBLE_EQ(*o.duration, 30.0);
  EXPECT_FALSE(o.with_landmarks);
  EXPECT_DOUBLE_EQ(o.odometry_delay, 0.2);
  EXPECT_FALSE(o.compensate_observer_motion);
  EXPECT_EQ(o.robots, (std::vector<int>{3, 1}));
  EXPECT_DOUBLE_EQ(o.initial_sigma.z(), 5 * M_PI / 180);
  EXPECT_FALSE(o.gate.enabled);
  EXPECT_FALSE(o.ci.gate.enabled);
  EXPECT_DOUBLE_EQ(*o.ci.fixed_omega, 0.4);
  EXPECT_EQ(o.ci.criterion, coopnav::estimation::CiCriterion::Determinant);
  EXPECT_EQ(o.ci.relative_scheme, coopnav::estimation::CiRelativeScheme::JointBound);
}

TEST(MrclamConfig, ErrorsNameFileLineKeyAndProblem) {
  struct Case {
    std::string yaml, expected;
  };
  const Case cases[] = {
      {"noise: [1, 2\n", "t.yaml:2: invalid YAML"},
      {"replay: {dt: 0.02}\n", "t.yaml:1: missing required key 'noise'"},
      {kNoise + "nosie: 1\n", "t.yaml:9: nosie: unknown key (valid: dataset, estimates, noise, provenance, replay)"},
      {"noise:\n  odometry:\n    v_abs: 0.01\n    v_fraction: 0.2\n    omega_fraction: 0.1\n  range: 0.1\n  bearing_deg: 2\n",
       "t.yaml:3: noise.odometry: missing required key 'omega_abs_deg'"},
      {"noise:\n  odometry:\n    v_abs: fast\n    v_fraction: 0.2\n    omega_abs_deg: 3\n    omega_fraction: 0.1\n"
       "  range: 0.1\n  bearing_deg: 2\n",
       "t.yaml:3: noise.odometry.v_abs: expected a number, got 'fast'"},
      {"noise:\n  odometry:\n    v_abs: 0\n    v_fraction: 0.2\n    omega_abs_deg: 3\n    omega_fraction: 0.1\n"
       "  range: 0.1\n  bearing_deg: 2\n",
       "t.yaml:3: noise.odometry.v_abs: must be > 0"},
      {kNoise + "replay:\n  dt: -0.02\n", "t.yaml:10: replay.dt: expected a finite number in (0, 10], got '-0.02'"},
      {kNoise + "replay:\n  dt: .nan\n", "t.yaml:10: replay.dt: expected a finite number"},
      {kNoise + "replay:\n  odometry_delay_s: -0.1\n",
       "t.yaml:10: replay.odometry_delay_s: expected a finite number in [0, 5], got '-0.1'"},
      {kNoise + "replay:\n  compensate_observer_motion: 2\n",
       "t.yaml:10: replay.compensate_observer_motion: expected true or false, got '2'"},
      {kNoise + "replay:\n  with_landmarks: maybe\n", "t.yaml:10: replay.with_landmarks: expected true or false, got 'maybe'"},
      {kNoise + "replay:\n  robots: [1, 2.5]\n", "t.yaml:10: replay.robots[1]: expected an integer robot id, got '2.5'"},
      {kNoise + "replay:\n  gate: {enabled: true, probability: 1}\n",
       "t.yaml:10: replay.gate.probability: expected a probability in (0, 1)"},
      {kNoise + "replay:\n  gate: {recovery: {after_s: -1}}\n",
       "t.yaml:10: replay.gate.recovery.after_s: expected a finite number in (0, "},
      {kNoise + "replay:\n  gate: {recovery: {after_s: 0}}\n", "t.yaml:10: replay.gate.recovery.after_s: expected a finite"},
      {kNoise + "replay:\n  gate: {recovery: {after_s: .nan}}\n",
       "t.yaml:10: replay.gate.recovery.after_s: expected a finite number"},
      {kNoise + "replay:\n  gate: {recovery: {min_rejections: 2.5}}\n",
       "t.yaml:10: replay.gate.recovery.min_rejections: expected an integer >= 1, got '2.5'"},
      {kNoise + "replay:\n  gate: {recovery: {min_rejections: 0}}\n",
       "t.yaml:10: replay.gate.recovery.min_rejections: expected a finite number in [1, "},
      {kNoise + "replay:\n  gate: {recovery: {position_sigma_max: -0.1}}\n",
       "t.yaml:10: replay.gate.recovery.position_sigma_max: expected a finite number in [0, "},
      {kNoise + "replay:\n  gate: {recovery: {heading_sigma_max_deg: .inf}}\n",
       "t.yaml:10: replay.gate.recovery.heading_sigma_max_deg: expected a finite number in [0, 180]"},
      {kNoise + "replay:\n  gate: {recovery: {after: 5}}\n",
       "t.yaml:10: replay.gate.recovery.after: unknown key (valid: after_s, enabled, heading_sigma_max_deg, "
       "min_rejections, position_sigma_max)"},
      {kNoise + "replay:\n  gate: {recovery: {enabled: sometimes}}\n",
       "t.yaml:10: replay.gate.recovery.enabled: expected true or false, got 'sometimes'"},
      {kNoise + "replay:\n  ci: {criterion: volume}\n",
       "t.yaml:10: replay.ci.criterion: expected 'trace' or 'determinant', got 'volume'"},
      {kNoise + "replay:\n  ci: {relative_update: both}\n",
       "t.yaml:10: replay.ci.relative_update: expected 'per_robot' or 'joint_bound', got 'both'"},
      {kNoise + "replay:\n  initial_sigma: {x: 0.1, y: 0.1}\n",
       "t.yaml:10: replay.initial_sigma: missing required key 'heading_deg'"},
  };
  for (const auto& c : cases) {
    const auto what = error_of(c.yaml);
    EXPECT_NE(what.find(c.expected), std::string::npos) << "got:      " << what << "\nexpected: " << c.expected;
  }
  EXPECT_NE(std::string([] {
              try {
                load_mrclam_config("/nonexistent/x.yaml");
              } catch (const std::exception& e) {
                return std::string(e.what());
              }
              return std::string();
            }()).find("/nonexistent/x.yaml: cannot open the config file"),
            std::string::npos);
}

TEST(MrclamNoise, RobustStatsOfContaminatedNormalSamples) {
  coopnav::models::Rng rng(42);
  std::vector<double> e;
  for (int i = 0; i < 20000; ++i) e.push_back(0.3 + 0.1 * rng.normal());
  for (int i = 0; i < 1000; ++i) e.push_back(5.0 + rng.normal());  // 4.8 % gross outliers
  const auto s = robust_stats(e, 5.0);
  EXPECT_NEAR(s.median, 0.3, 0.01);
  EXPECT_NEAR(s.sigma, 0.1, 0.01);
  EXPECT_NEAR(s.inlier_std, 0.1, 0.005);
  EXPECT_NEAR(s.outlier_fraction, 1000.0 / 21000.0, 0.003);
}

TEST(MrclamNoise, Dataset6ValuesArePlausible) {
  COOPNAV_REQUIRE_MRCLAM6(d);
  NoiseEstimationOptions o;
  o.start = 100.0;
  o.duration = 200.0;
  const auto r = estimate_mrclam_noise(*d, o);
  EXPECT_GT(r.odometry.windows, 500);
  EXPECT_GT(r.all.n, 1000);
  EXPECT_GT(r.all.range.sigma, 0.005);
  EXPECT_LT(r.all.range.sigma, 0.5);
  EXPECT_LT(r.all.bearing.sigma, 0.2);
  EXPECT_GT(r.all.outlier_fraction, 0.0);
  EXPECT_LT(r.all.outlier_fraction, 0.3);
  EXPECT_GT(r.recommended.odometry.v_abs + r.recommended.odometry.v_fraction, 0.0);
}
