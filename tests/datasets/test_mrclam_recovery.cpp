// The gate's recovery rule (estimation/common.hpp, GateRecoveryOptions) on MRCLAM dataset 6: one robot's odometry
// reports a 30 deg turn it did not make (a wheel-slip-like fault its covariance does not know), and every
// cooperative algorithm must bring that robot back to its unperturbed error within a stated time, with the shipped
// config (inflated, consistent noise: there the gate does not even lock the robot out) and with the white noise
// model as estimated (over-confident by ~10x in NEES, the config before issue 17: there the rule is what brings
// the robot back; without it at least one algorithm stays lost, so the test can fail). With the rule triggered
// IMDCL (Algorithms 2 and 3) still equals the centralized filter.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include "coopnav/datasets/mrclam_config.hpp"
#include "coopnav/datasets/mrclam_noise.hpp"
#include "coopnav/datasets/mrclam_run.hpp"
#include "coopnav/models/angles.hpp"
#include "coopnav/models/pose2.hpp"
#include "coopnav/protocol/team_runner.hpp"
#include "mrclam_test_data.hpp"
#include "team_difference.hpp"

using namespace coopnav;
using namespace coopnav::datasets;
using protocol::Algorithm;

namespace {

// A 200 s window of dataset 6 (100 .. 300 s from the time origin) and a 30 deg fault.
constexpr double kStart = 100.0, kDuration = 200.0, kTurnDeg = 30.0;

// The faults tested: robot, time into the window, and the stated recovery bound. Measured (Release) recovery
// times with the shipped config, centralized / imdcl / ci / naive: 3.9 / 3.9 / 3.9 / 3.9 s, 34.7 / 34.7 / 60.9 /
// 34.6 s, 3.1 s (all), 2.7 s (all), no recovery event. With the white model, with the rule, and without it:
//   robot 3 at  50 s: 6.06 / 6.06 / 6.06 / 6.06 s (one event after 5.0 s of lockout); without 136 / 136 / 115 / never
//   robot 3 at 100 s: 34.4 / 34.4 / 59.9 / 35.6 s (few readings: 27 s until the 10th rejection); without never (all)
//   robot 1 at 140 s: 41.6 / 41.6 / 41.6 / 43.7 s; without never (all)
//   robot 5 at 140 s: 13.8 / 13.8 / 13.3 / 13.8 s; without 44.1 / 44.1 / never / never
// Each bound is about 1.5 x the slowest with the rule. Faults that do not lock the robot out (robot 2 at 50 s,
// robot 4 at 140 s, ...) need no rule and are not listed; robot 1 at 30 or 50 s, never locked out, converges
// slowly under CI and naive whatever the gate does (docs/MRCLAM.md).
struct Fault {
  int robot;
  double at;     ///< s into the window
  double bound;  ///< s
};
const Fault kFaults[] = {{3, 50.0, 15.0}, {3, 100.0, 90.0}, {1, 140.0, 60.0}, {5, 140.0, 25.0}};
// Recovered: from some time on to the end of the window, the perturbed run's errors are within these margins of
// the same algorithm's unperturbed errors.
constexpr double kPositionMargin = 0.05, kHeadingMarginDeg = 2.0;

enum class Noise { kShipped, kWhite };

MrclamOptions options(bool recovery, Noise noise = Noise::kShipped) {
  const char* cfg = std::getenv("COOPNAV_MRCLAM_CONFIG");  // another config, as in test_mrclam_run's table
  auto o = load_mrclam_config(cfg ? std::string(cfg) : std::string(COOPNAV_SOURCE_DIR) + "/configs/mrclam/dataset6.yaml").options;
  if (noise == Noise::kWhite) {  // the white model of coopnav-mrclam-noise on the whole run, before any inflation
    static const MrclamNoise white = estimate_mrclam_noise(*::coopnav::datasets::testing::mrclam6(), NoiseEstimationOptions{}).recommended;
    o.noise = white;
  }
  o.start = kStart;
  o.duration = kDuration;
  o.gate.recovery.enabled = recovery;
  o.ci.gate = o.gate;
  return o;
}

/// The input with robot `robot`'s odometry of the first step at or after `at` (s into the window) turned by
/// `turn_deg` more. Q of that step stays what the replay computed from the true reading: the filters do not know.
protocol::RunInput with_fault(protocol::RunInput in, int robot, double at, double turn_deg) {
  for (auto& s : in.steps) {
    if (s.t + 1e-9 < at) continue;
    for (auto& u : s.odometry) {
      if (u.robot == robot) u.u(models::UnicycleInputLayout::kOmega) += turn_deg * M_PI / 180.0 / in.dt;
    }
    break;
  }
  return in;
}

struct Errors {
  std::vector<double> t, position, heading_deg;
};
Errors errors(const protocol::RunInput& in, const protocol::RobotTrack& track) {
  Errors e;
  for (const auto& s : track.estimates) {
    const Eigen::VectorXd& truth = in.truth.at(track.id).at(static_cast<std::size_t>(s.step));
    e.t.push_back(s.t);
    e.position.push_back((models::position_of(s.x) - models::position_of(truth)).norm());
    e.heading_deg.push_back(std::abs(models::angle_diff(models::heading_of(s.x), models::heading_of(truth))) * 180.0 / M_PI);
  }
  return e;
}

/// Seconds from the fault until the perturbed errors stay within the margins of the unperturbed ones to the end
/// of the window; +inf if they are still outside in the last 10 s (not recovered).
double recovery_time(const Errors& faulty, const Errors& clean, double fault_at) {
  double last_outside = -1.0;
  for (std::size_t k = 0; k < faulty.t.size(); ++k) {
    if (faulty.t[k] < fault_at) continue;
    if (faulty.position[k] > clean.position[k] + kPositionMargin ||
        faulty.heading_deg[k] > clean.heading_deg[k] + kHeadingMarginDeg) {
      last_outside = faulty.t[k];
    }
  }
  if (last_outside < 0.0) return 0.0;
  if (last_outside > faulty.t.back() - 10.0) return std::numeric_limits<double>::infinity();
  return last_outside - fault_at;
}

const std::vector<Algorithm>& cooperative() {
  static const std::vector<Algorithm> a{protocol::algorithm("centralized"), protocol::algorithm("imdcl"),
                                        protocol::algorithm("ci"), protocol::algorithm("naive")};
  return a;
}

struct Outcome {
  double recovery_s = 0.0;
  double worst_heading_deg = 0.0;        ///< largest excess of the perturbed heading error over the clean one
  long events = 0;                       ///< recovery events of the faulty robot
  double longest_lockout_s = 0.0;
};
Outcome run_fault(const protocol::RunInput& clean, const Fault& fault, Algorithm alg) {
  const auto faulty = with_fault(clean, fault.robot, fault.at, kTurnDeg);
  const auto c = protocol::run_team_in_process(clean, alg);
  const auto f = protocol::run_team_in_process(faulty, alg);
  const Errors ec = errors(clean, c.robots.at(fault.robot)), ef = errors(faulty, f.robots.at(fault.robot));
  Outcome o;
  o.recovery_s = recovery_time(ef, ec, fault.at);
  for (std::size_t k = 0; k < ef.t.size(); ++k) {
    if (ef.t[k] > fault.at - 1e-9) o.worst_heading_deg = std::max(o.worst_heading_deg, ef.heading_deg[k] - ec.heading_deg[k]);
  }
  if (f.gate_by_robot.count(fault.robot)) {
    o.events = f.gate_by_robot.at(fault.robot).recovery_events;
    o.longest_lockout_s = f.gate_by_robot.at(fault.robot).longest_lockout_s;
  }
  return o;
}

}  // namespace

// The fault itself: dead reckoning integrates the odometry, so its heading differs by exactly the injected turn
// from the fault on (and its position not at all at the fault's step); the other robots are untouched.
TEST(MrclamRecovery, TheFaultTurnsTheDeadReckonedHeadingBy30Degrees) {
  COOPNAV_REQUIRE_MRCLAM6(d);
  const Fault fault = kFaults[0];
  const auto clean = mrclam_run_input(*d, options(true));
  const auto faulty = with_fault(clean, fault.robot, fault.at, kTurnDeg);
  const auto dr = protocol::algorithm("dead_reckoning");
  const auto c = protocol::run_team_in_process(clean, dr), f = protocol::run_team_in_process(faulty, dr);
  const auto &ec = c.robots.at(fault.robot).estimates, &ef = f.robots.at(fault.robot).estimates;
  ASSERT_EQ(ec.size(), ef.size());
  for (std::size_t k = 0; k < ec.size(); ++k) {
    const double turn = models::angle_diff(models::heading_of(ef[k].x), models::heading_of(ec[k].x)) * 180.0 / M_PI;
    EXPECT_NEAR(turn, ec[k].t < fault.at - 1e-9 ? 0.0 : kTurnDeg, 1e-6) << "t = " << ec[k].t;
    if (std::abs(ec[k].t - fault.at) < 1e-9) EXPECT_LT((ef[k].x - ec[k].x).head<2>().norm(), 1e-12);
  }
  for (const auto& [id, t] : c.robots) {
    if (id != fault.robot) EXPECT_EQ(t.estimates.back().x, f.robots.at(id).estimates.back().x) << "robot " << id;
  }
}

class MrclamFault : public ::testing::TestWithParam<Fault> {};

namespace {

/// Every cooperative algorithm brings the faulty robot back within the fault's bound; `locks_out`: the fault must
/// also have locked it out (a recovery event fired).
void expect_every_algorithm_recovers(const protocol::RunInput& clean, const Fault& fault, const char* label,
                                     bool locks_out) {
  for (Algorithm alg : cooperative()) {
    const Outcome o = run_fault(clean, fault, alg);
    std::printf("%-16s %-12s robot %d, fault at %.0f s: heading error up to +%.1f deg over the clean run, "
                "recovered in %.2f s (bound %.0f s), %ld recovery events, longest lockout %.2f s\n",
                label, protocol::to_string(alg), fault.robot, fault.at, o.worst_heading_deg, o.recovery_s, fault.bound,
                o.events, o.longest_lockout_s);
    // The fault took hold (else the test would prove nothing): the heading was off by about the injected turn.
    EXPECT_GT(o.worst_heading_deg, 0.8 * kTurnDeg) << protocol::to_string(alg);
    if (locks_out) EXPECT_GE(o.events, 1) << protocol::to_string(alg) << ": the fault should have locked the robot out";
    EXPECT_LE(o.recovery_s, fault.bound) << protocol::to_string(alg);
  }
}

}  // namespace

// With the shipped config every cooperative algorithm brings the robot back within the stated bound.
TEST_P(MrclamFault, EveryAlgorithmRecoversWithinTheBound) {
  COOPNAV_REQUIRE_MRCLAM6(d);
  expect_every_algorithm_recovers(mrclam_run_input(*d, options(true)), GetParam(), "shipped config", false);
}

// With the over-confident white model the fault locks the robot out; the rule brings it back within the bound.
TEST_P(MrclamFault, OverConfidentFilterRecoversWithTheRule) {
  COOPNAV_REQUIRE_MRCLAM6(d);
  expect_every_algorithm_recovers(mrclam_run_input(*d, options(true, Noise::kWhite)), GetParam(), "white, rule", true);
}

// The same fault, white model, without the rule: a hard gate on an over-confident filter keeps the robot of at least one
// algorithm lost beyond the bound (in every case listed, one stays lost to the end of the window), which is why
// the rule exists and why the test above can fail.
TEST_P(MrclamFault, WithoutTheRuleSomeAlgorithmStaysLost) {
  COOPNAV_REQUIRE_MRCLAM6(d);
  const Fault fault = GetParam();
  const auto clean = mrclam_run_input(*d, options(false, Noise::kWhite));
  int slow = 0, never = 0;
  for (Algorithm alg : cooperative()) {
    const Outcome o = run_fault(clean, fault, alg);
    std::printf("without recovery %-12s robot %d, fault at %.0f s: recovered in %.2f s, longest lockout %.2f s\n",
                protocol::to_string(alg), fault.robot, fault.at, o.recovery_s, o.longest_lockout_s);
    EXPECT_EQ(o.events, 0);
    if (o.recovery_s > fault.bound) ++slow;
    if (std::isinf(o.recovery_s)) ++never;
  }
  EXPECT_GE(slow, 1) << "no algorithm needs the rule on this fault: the test above proves nothing";
  EXPECT_GE(never, 1);
}

INSTANTIATE_TEST_SUITE_P(Dataset6, MrclamFault, ::testing::ValuesIn(kFaults), [](const auto& info) {
  return "Robot" + std::to_string(info.param.robot) + "At" + std::to_string(static_cast<int>(info.param.at)) + "s";
});

// Recovery events fire at the same steps in the centralized filter and in both IMDCL variants (each decides from
// its own gate outcomes; the extra noise enters P^i only), so IMDCL still equals Algorithm 1.
TEST(MrclamRecovery, ImdclEqualsCentralizedWithRecoveryEvents) {
  COOPNAV_REQUIRE_MRCLAM6(d);
  const Fault fault = kFaults[1];  // robot 3 at 100 s
  const auto faulty =
      with_fault(mrclam_run_input(*d, options(true, Noise::kWhite)), fault.robot, fault.at, kTurnDeg);
  const auto c = protocol::run_team_in_process(faulty, protocol::algorithm("centralized"));
  ASSERT_TRUE(c.gate_by_robot.count(fault.robot));
  ASSERT_GE(c.gate_by_robot.at(fault.robot).recovery_events, 1);
  for (Algorithm alg : {protocol::algorithm("imdcl"), protocol::algorithm("imdcl_row")}) {
    SCOPED_TRACE(protocol::to_string(alg));
    const auto r = protocol::run_team_in_process(faulty, alg);
    EXPECT_EQ(r.gate_rejections, c.gate_rejections);
    for (const auto& [id, s] : c.gate_by_robot) {
      ASSERT_TRUE(r.gate_by_robot.count(id));
      EXPECT_EQ(r.gate_by_robot.at(id).recovery_events, s.recovery_events) << "robot " << id;
      EXPECT_EQ(r.gate_by_robot.at(id).rejected, s.rejected) << "robot " << id;
      EXPECT_EQ(r.gate_by_robot.at(id).accepted, s.accepted) << "robot " << id;
    }
    const double worst = coopnav::datasets::testing::largest_relative_difference(c, r);
    ASSERT_LE(worst, 1e-9);
    std::printf("%s vs centralized with %ld recovery events of robot %d: largest relative difference %.3g\n",
                protocol::to_string(alg), c.gate_by_robot.at(fault.robot).recovery_events, fault.robot, worst);
  }
}
