// Simulator: bit reproducibility, one-robot streams equal to the full streams, noise statistics against the configured
// sigmas (chi-square and sample variances on seeded large samples), schedule semantics of Kia Figs. 3 and 7,
// leave_at, random graph frequencies, random walk kept in its box.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <map>
#include <set>
#include <tuple>

#include "coopnav/io/scenario.hpp"
#include "coopnav/models/angles.hpp"
#include "coopnav/models/measurement_models.hpp"
#include "coopnav/models/pose2.hpp"
#include "coopnav/sim/simulator.hpp"

using namespace coopnav;
using models::MeasurementKind;
using models::MeasurementSample;
using models::OdometrySample;
using models::StepData;

namespace {

std::string config(const std::string& name) { return std::string(COOPNAV_SOURCE_DIR) + "/configs/scenarios/" + name; }

bool bit_equal(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}
bool bit_equal(const OdometrySample& a, const OdometrySample& b) {
  return a.robot == b.robot && a.step == b.step && a.t == b.t && bit_equal(a.u, b.u) && bit_equal(a.Q, b.Q);
}
bool bit_equal(const MeasurementSample& a, const MeasurementSample& b) {
  return a.step == b.step && a.t == b.t && a.observer == b.observer && a.target == b.target && a.kind == b.kind &&
         bit_equal(a.z, b.z) && bit_equal(a.R, b.R) && bit_equal(a.landmark_position, b.landmark_position) &&
         bit_equal(a.landmark_covariance, b.landmark_covariance);
}

using Key = std::tuple<int, MeasurementKind, int>;
std::vector<Key> keys(const StepData& d) {
  std::vector<Key> v;
  for (const auto& m : d.measurements) v.emplace_back(m.observer, m.kind, m.target);
  return v;
}

/// Two robots; robot 1 measures robot 2 with every relative kind, its own position and a landmark, every step.
const char* kAllKinds = R"(
name: all_kinds
seed: 11
dt: 0.1
duration: 400
robots:
  - id: 1
    initial_pose: {x: 0, y: 0, heading_deg: 170}
    motion: {type: constant, speed: 0.5, turn_rate_deg: 6}
    odometry_noise: {speed_fraction: 0.1, speed_abs: 0.01, turn_rate_deg: 2}
    measurement_noise:
      relative_pose: {x: 0.05, y: 0.08, heading_deg: 3}
      relative_position: {x: 0.02, y: 0.04}
      range: {range: 0.03}
      bearing: {bearing_deg: 4}
      range_bearing: {range: 0.06, bearing_deg: 2}
      absolute_position: {x: 0.3, y: 0.1}
      known_landmark: {range: 0.07, bearing_deg: 5}
  - id: 2
    initial_pose: {x: 8, y: 1, heading_deg: -170}
    motion: {type: constant, speed: 0.3, turn_rate_deg: -8}
    odometry_noise: {speed_fraction: 0.2, turn_rate_deg: 1}
landmarks:
  - {id: 50, x: -5, y: 12, sigma: 0}
schedule:
  - {observer: 1, target: 2, kind: relative_pose}
  - {observer: 1, target: 2, kind: relative_position}
  - {observer: 1, target: 2, kind: range}
  - {observer: 1, target: 2, kind: bearing}
  - {observer: 1, target: 2, kind: range_bearing}
  - {observer: 1, kind: absolute_position}
  - {observer: 1, kind: known_landmark, target: 50}
)";

}  // namespace

TEST(Simulator, BitReproducibleFromSeed) {
  const io::Scenario sc = io::load_scenario(config("random_8robots.yaml"));
  const auto a = sim::Simulator(sc).generate();
  const auto b = sim::Simulator(sc).generate();
  ASSERT_EQ(a.size(), b.size());
  std::size_t n_meas = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a[k].odometry.size(), b[k].odometry.size());
    ASSERT_EQ(a[k].measurements.size(), b[k].measurements.size()) << k;
    for (std::size_t i = 0; i < a[k].odometry.size(); ++i) ASSERT_TRUE(bit_equal(a[k].odometry[i], b[k].odometry[i]));
    for (std::size_t i = 0; i < a[k].measurements.size(); ++i)
      ASSERT_TRUE(bit_equal(a[k].measurements[i], b[k].measurements[i]));
    n_meas += a[k].measurements.size();
  }
  EXPECT_GT(n_meas, 1000u);
  // A different seed changes the world and the noise.
  io::Scenario other = sc;
  other.seed = 9;
  const auto c = sim::Simulator(other).generate();
  EXPECT_FALSE(bit_equal(c[10].odometry[0], a[10].odometry[0]));
}

TEST(Simulator, OneRobotStreamsEqualFullStreams) {
  for (const char* file : {"random_8robots.yaml", "kia_fig7.yaml", "kia_fig3.yaml"}) {
    const sim::Simulator s(io::load_scenario(config(file)));
    for (std::uint64_t run : {0u, 3u}) {
      const auto full = s.generate({std::nullopt, run});
      for (int id : s.robot_ids()) {
        sim::SensorStream own(s, {id, run});
        for (const StepData& f : full) {
          ASSERT_FALSE(own.done());
          const StepData d = own.next();
          ASSERT_EQ(d.step, f.step);
          std::vector<const OdometrySample*> fo;
          for (const auto& o : f.odometry)
            if (o.robot == id) fo.push_back(&o);
          std::vector<const MeasurementSample*> fm;
          for (const auto& m : f.measurements)
            if (m.observer == id) fm.push_back(&m);
          ASSERT_EQ(d.odometry.size(), fo.size()) << file << " robot " << id << " step " << d.step;
          ASSERT_EQ(d.measurements.size(), fm.size()) << file << " robot " << id << " step " << d.step;
          for (std::size_t i = 0; i < fo.size(); ++i) ASSERT_TRUE(bit_equal(d.odometry[i], *fo[i]));
          for (std::size_t i = 0; i < fm.size(); ++i) ASSERT_TRUE(bit_equal(d.measurements[i], *fm[i]));
        }
        EXPECT_TRUE(own.done());
      }
    }
  }
}

TEST(Simulator, MonteCarloRunsShareTheWorldNotTheNoise) {
  const sim::Simulator s(io::load_scenario(config("kia_fig3.yaml")));
  const auto r0 = s.generate({std::nullopt, 0});
  const auto r1 = s.generate({std::nullopt, 1});
  ASSERT_EQ(keys(r0[500]), keys(r1[500]));
  EXPECT_FALSE(bit_equal(r0[500].measurements[0].z, r1[500].measurements[0].z));
  EXPECT_FALSE(bit_equal(r0[500].odometry[0].u, r1[500].odometry[0].u));
  EXPECT_FALSE(bit_equal(s.initial_condition(1, 0).x_hat, s.initial_condition(1, 1).x_hat));
}

TEST(Simulator, TruthFollowsTheUnicycle) {
  const sim::Simulator s(io::load_scenario(config("kia_fig3.yaml")));
  for (int id : s.robot_ids()) {
    for (long k = 0; k < s.num_steps(); ++k) {
      ASSERT_TRUE(bit_equal(s.truth(id, k + 1), s.motion_model(id).propagate(s.truth(id, k), s.true_input(id, k), 0.1)));
    }
  }
  // Robot 3: segments of 20 s straight (0.5 m/s) and 20 s turning (0.4 m/s, 9 deg/s), repeated.
  EXPECT_EQ(s.true_input(3, 0), models::make_unicycle_input(0.5, 0.0));
  EXPECT_EQ(s.true_input(3, 199), models::make_unicycle_input(0.5, 0.0));
  EXPECT_EQ(s.true_input(3, 200), models::make_unicycle_input(0.4, models::deg2rad(9)));
  EXPECT_EQ(s.true_input(3, 400), models::make_unicycle_input(0.5, 0.0));
  // Robot 1: constant circle of radius V / omega; the discretized circle keeps its radius to O(dt).
  const double radius = 0.4 / models::deg2rad(4.0);
  const Eigen::Vector2d centre(0.0, radius);
  for (long k = 0; k <= s.num_steps(); k += 100)
    EXPECT_NEAR((models::position_of(s.truth(1, k)) - centre).norm(), radius, 0.05);
}

TEST(Simulator, KiaFig3ScheduleWindows) {
  const sim::Simulator s(io::load_scenario(config("kia_fig3.yaml")));
  for (const StepData& d : s.generate()) {
    const long k = d.step;
    std::vector<Key> expected;
    if (k >= 100 && k < 900) expected.emplace_back(1, MeasurementKind::RelativePose, 2);  // [10, 90) s
    if (k >= 900 && k < 1100) expected.emplace_back(3, MeasurementKind::RelativePose, 1);  // [90, 110) s
    if (k >= 1900 && k < 2400) expected.emplace_back(1, MeasurementKind::AbsolutePosition, -1);  // [190, 240) s
    ASSERT_EQ(keys(d), expected) << "step " << k;
    EXPECT_DOUBLE_EQ(d.t, 0.1 * static_cast<double>(k));
    ASSERT_EQ(d.odometry.size(), 3u);
  }
}

TEST(Simulator, KiaFig7AlternatesTargetsEvery50s) {
  const sim::Simulator s(io::load_scenario(config("kia_fig7.yaml")));
  std::map<int, int> switches_seen;
  int last_target = 0;
  for (const StepData& d : s.generate()) {
    const long k = d.step;
    if (k < 100) {
      ASSERT_TRUE(d.measurements.empty()) << k;
      continue;
    }
    const int expected_target = ((k - 100) / 500) % 2 == 0 ? 1 : 2;  // 1 on [10, 60), 2 on [60, 110), ...
    ASSERT_EQ(keys(d), (std::vector<Key>{{3, MeasurementKind::RelativePose, expected_target}})) << k;
    if (expected_target != last_target) switches_seen[static_cast<int>(k)] = expected_target;
    last_target = expected_target;
  }
  const std::map<int, int> expected = {{100, 1}, {600, 2}, {1100, 1}, {1600, 2}, {2100, 1}, {2600, 2}};
  EXPECT_EQ(switches_seen, expected);
}

TEST(Simulator, MeasurementNoiseMatchesConfiguredSigmas) {
  const sim::Simulator s(io::parse_scenario(kAllKinds, "all_kinds.yaml"));
  const io::RobotConfig& r1 = s.scenario().robot(1);
  std::map<MeasurementKind, std::vector<Eigen::VectorXd>> errors;
  for (const StepData& d : s.generate()) {
    for (const MeasurementSample& m : d.measurements) {
      const Eigen::VectorXd& xa = s.truth(m.observer, m.step);
      Eigen::VectorXd h;
      if (m.kind == MeasurementKind::KnownLandmark) {
        h = models::KnownLandmarkModel(m.landmark_position).predict(xa, nullptr);
      } else if (models::is_relative(m.kind)) {
        const Eigen::VectorXd& xb = s.truth(m.target, m.step);
        h = models::make_measurement_model(m.kind)->predict(xa, &xb);
      } else {
        h = models::make_measurement_model(m.kind)->predict(xa, nullptr);
      }
      const Eigen::VectorXd sig = r1.sensor_noise.at(m.kind);
      ASSERT_TRUE(bit_equal(m.R, Eigen::MatrixXd(sig.array().square().matrix().asDiagonal())));
      errors[m.kind].push_back(models::measurement_residual(m.kind, m.z, h));
      // Angles in z are wrapped.
      const auto& comps = models::measurement_components(m.kind);
      for (std::size_t c = 0; c < comps.size(); ++c)
        if (comps[c].is_angle) {
          ASSERT_TRUE(m.z(c) > -models::kPi && m.z(c) <= models::kPi);
        }
    }
  }
  ASSERT_EQ(errors.size(), 7u);
  for (const auto& [kind, errs] : errors) {
    const Eigen::VectorXd sig = r1.sensor_noise.at(kind);
    const double n = static_cast<double>(errs.size());
    ASSERT_EQ(errs.size(), 4000u) << models::to_string(kind);
    // chi-square: sum of e^T R^-1 e over n samples ~ chi2(n d): mean n d, sd sqrt(2 n d).
    double chi2 = 0.0;
    Eigen::VectorXd var = Eigen::VectorXd::Zero(sig.size()), mean = Eigen::VectorXd::Zero(sig.size());
    for (const auto& e : errs) {
      chi2 += (e.array() / sig.array()).square().sum();
      var += e.array().square().matrix();
      mean += e;
    }
    const double dof = n * static_cast<double>(sig.size());
    EXPECT_NEAR(chi2, dof, 5.0 * std::sqrt(2.0 * dof)) << models::to_string(kind);
    for (Eigen::Index c = 0; c < sig.size(); ++c) {
      EXPECT_NEAR(var(c) / n / (sig(c) * sig(c)), 1.0, 5.0 * std::sqrt(2.0 / n)) << models::to_string(kind) << " " << c;
      EXPECT_NEAR(mean(c) / n, 0.0, 5.0 * sig(c) / std::sqrt(n)) << models::to_string(kind) << " " << c;
    }
  }
}

TEST(Simulator, OdometryNoiseMatchesConfiguredSigmas) {
  const sim::Simulator s(io::parse_scenario(kAllKinds, "all_kinds.yaml"));
  for (int id : {1, 2}) {
    const models::UnicycleNoise& noise = s.scenario().robot(id).odometry_noise;
    double chi2 = 0.0, var_v = 0.0, var_w = 0.0;
    long n = 0;
    for (const StepData& d : s.generate()) {
      for (const OdometrySample& o : d.odometry) {
        if (o.robot != id) continue;
        const Eigen::VectorXd& u = s.true_input(id, o.step - 1);  // u(k-1) arrives at step k
        const Eigen::VectorXd e = o.u - u;
        const double sv = noise.speed_sigma(u(0)), sw = noise.turn_rate_sigma;
        chi2 += (e(0) / sv) * (e(0) / sv) + (e(1) / sw) * (e(1) / sw);
        var_v += e(0) * e(0) / (sv * sv);
        var_w += e(1) * e(1) / (sw * sw);
        ASSERT_TRUE(bit_equal(o.Q, s.motion_model(id).input_noise(o.u)));  // Q at the measured input
        ++n;
      }
    }
    ASSERT_EQ(n, 4000);
    EXPECT_NEAR(chi2, 2.0 * n, 5.0 * std::sqrt(4.0 * n)) << id;
    EXPECT_NEAR(var_v / n, 1.0, 5.0 * std::sqrt(2.0 / n)) << id;
    EXPECT_NEAR(var_w / n, 1.0, 5.0 * std::sqrt(2.0 / n)) << id;
  }
}

TEST(Simulator, InitialEstimateAndLandmarkSpread) {
  io::Scenario sc = io::load_scenario(config("random_8robots.yaml"));
  const sim::Simulator s(sc);
  const Eigen::Vector3d sig = sc.robot(3).initial_sigma;
  Eigen::Vector3d var = Eigen::Vector3d::Zero();
  Eigen::Vector2d lvar = Eigen::Vector2d::Zero();
  const int runs = 4000;
  for (int r = 0; r < runs; ++r) {
    const sim::InitialCondition ic = s.initial_condition(3, static_cast<std::uint64_t>(r));
    const Eigen::VectorXd e = s.motion_model(3).difference(ic.x_hat, s.truth(3, 0));
    var += e.array().square().matrix();
    lvar += (s.true_landmark_position(101, static_cast<std::uint64_t>(r)) - sc.landmark(101).position).array().square().matrix();
  }
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(var(c) / runs / (sig(c) * sig(c)), 1.0, 5.0 * std::sqrt(2.0 / runs)) << c;
  for (int c = 0; c < 2; ++c) EXPECT_NEAR(lvar(c) / runs / (0.02 * 0.02), 1.0, 5.0 * std::sqrt(2.0 / runs)) << c;
  EXPECT_EQ(s.initial_condition(3).P, Eigen::MatrixXd(sig.array().square().matrix().asDiagonal()));
  // Landmark with sigma 0 is exactly where it is published.
  EXPECT_EQ(s.true_landmark_position(102, 5), sc.landmark(102).position);
  sc.initial_estimate = "truth";
  EXPECT_EQ(sim::Simulator(sc).initial_condition(3, 7).x_hat, s.truth(3, 0));
}

TEST(Simulator, Random8RobotsGraphLeaveAndOrder) {
  const sim::Simulator s(io::load_scenario(config("random_8robots.yaml")));
  const io::RandomGraphEntry& g = s.scenario().random_graphs[0];
  long pair_steps = 0, graph_hits = 0;
  std::map<MeasurementKind, long> per_kind;
  std::set<std::pair<int, int>> directed_pairs_seen;
  bool robot8_observed_before = false, robot8_observer_before = false;
  for (const StepData& d : s.generate()) {
    const bool in8 = d.t < 30.0;
    for (int i : s.robot_ids())
      for (int j : s.robot_ids())
        if (i != j && s.in_team(i, d.step) && s.in_team(j, d.step)) ++pair_steps;
    // Canonical order, no duplicates.
    for (std::size_t i = 1; i < d.measurements.size(); ++i)
      ASSERT_TRUE(models::canonical_less(d.measurements[i - 1], d.measurements[i])) << d.step;
    // Robot 8 leaves at 30 s: no odometry, never observer or target afterwards.
    bool has_odo8 = false;
    for (const auto& o : d.odometry) has_odo8 |= o.robot == 8;
    ASSERT_EQ(has_odo8, in8) << d.step;
    for (const auto& m : d.measurements) {
      if (!in8) {
        ASSERT_TRUE(m.observer != 8 && !(models::is_relative(m.kind) && m.target == 8)) << d.step;
      }
      if (models::is_relative(m.kind)) {
        ++graph_hits;
        ++per_kind[m.kind];
        directed_pairs_seen.insert({m.observer, m.target});
        robot8_observed_before |= m.target == 8;
        robot8_observer_before |= m.observer == 8;
      }
    }
  }
  EXPECT_TRUE(robot8_observed_before);
  EXPECT_TRUE(robot8_observer_before);
  EXPECT_EQ(directed_pairs_seen.size(), 56u);  // both directions of every pair occur
  // Binomial(pair_steps, p).
  const double p = g.probability, n = static_cast<double>(pair_steps);
  EXPECT_NEAR(static_cast<double>(graph_hits), p * n, 5.0 * std::sqrt(n * p * (1 - p)));
  ASSERT_EQ(per_kind.size(), 5u);
  const double share = static_cast<double>(graph_hits) / 5.0;
  for (const auto& [kind, count] : per_kind)
    EXPECT_NEAR(static_cast<double>(count), share, 5.0 * std::sqrt(share * 0.8)) << models::to_string(kind);
}

TEST(Simulator, RandomWalkStaysInItsBoxAndDependsOnSeed) {
  const char* yaml = R"(
name: walk
seed: 21
dt: 0.1
duration: 2000
robots:
  - id: 1
    initial_pose: {x: 1, y: 2, heading_deg: 10}
    motion: {type: random_walk, speed: 0.5, max_turn_rate_deg: 30, change_every: 1.5,
             box: {x_min: -5, x_max: 5, y_min: -4, y_max: 6}}
    odometry_noise: {speed_fraction: 0.1, turn_rate_deg: 1}
)";
  io::Scenario sc = io::parse_scenario(yaml, "walk.yaml");
  const sim::Simulator s(sc);
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e9), hi = -lo;
  std::set<double> turn_rates;
  for (long k = 0; k <= s.num_steps(); ++k) {
    const Eigen::Vector2d p = models::position_of(s.truth(1, k));
    ASSERT_GE(p.x(), -5.0) << k;
    ASSERT_LE(p.x(), 5.0) << k;
    ASSERT_GE(p.y(), -4.0) << k;
    ASSERT_LE(p.y(), 6.0) << k;
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
    if (k < s.num_steps()) {
      ASSERT_LE(std::abs(s.true_input(1, k)(1)), models::deg2rad(30.0) + 1e-12);
      turn_rates.insert(s.true_input(1, k)(1));
    }
  }
  // It explores the box rather than circling in a corner.
  EXPECT_LT(lo.x(), -3.0);
  EXPECT_GT(hi.x(), 3.0);
  EXPECT_LT(lo.y(), -2.0);
  EXPECT_GT(hi.y(), 4.0);
  EXPECT_GT(turn_rates.size(), 100u);
  sc.seed = 22;
  EXPECT_FALSE(bit_equal(sim::Simulator(sc).truth(1, 500), s.truth(1, 500)));
  EXPECT_TRUE(bit_equal(sim::Simulator(io::parse_scenario(yaml, "walk.yaml")).truth(1, 500), s.truth(1, 500)));
}

// stationary_5robots.yaml is the step-rate benchmark's control (BENCHMARKS.md "Step rate"): its readings must come
// at the same rate in every tenth of the run, at dataset 6's densities (0.098 robot-to-robot and 0.35 landmark
// readings per step). Expected: 0.1 per step (20 ordered pairs x 0.005) and 5/14 per step (one landmark per robot
// every 14 steps); a tenth holds 4500 steps, so a Poisson count of 450 has sd 21 and the 15 % band is > 3 sd.
TEST(Simulator, StationaryScenarioReadsAtTheSameRateInEveryTenth) {
  const sim::Simulator sim(io::load_scenario(config("stationary_5robots.yaml")));
  const auto steps = sim.generate();
  ASSERT_EQ(steps.size(), 45000u);
  std::vector<int> robot_readings(10, 0), landmark_readings(10, 0);
  for (const auto& s : steps) {
    const std::size_t tenth = std::min<std::size_t>(9, static_cast<std::size_t>((s.step - 1) * 10 / 45000));
    for (const auto& z : s.measurements) {
      if (z.kind == MeasurementKind::KnownLandmark) {
        ++landmark_readings[tenth];
      } else {
        ASSERT_EQ(z.kind, MeasurementKind::RangeBearing);
        ++robot_readings[tenth];
      }
    }
  }
  for (std::size_t i = 0; i < 10; ++i) {
    SCOPED_TRACE("tenth " + std::to_string(i));
    EXPECT_NEAR(robot_readings[i], 0.1 * 4500, 0.15 * 0.1 * 4500);
    EXPECT_NEAR(landmark_readings[i], 4500.0 * 5 / 14, 0.02 * 4500.0 * 5 / 14);  // deterministic schedule
  }
}
