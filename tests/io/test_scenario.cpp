// Scenario loading: the shipped configs parse to the paper's numbers (units converted), schedule times become steps.
#include <gtest/gtest.h>

#include "coopnav/io/scenario.hpp"
#include "coopnav/models/angles.hpp"

using namespace coopnav;
using models::deg2rad;
using models::MeasurementKind;

namespace {
std::string config(const std::string& name) { return std::string(COOPNAV_SOURCE_DIR) + "/configs/scenarios/" + name; }
}  // namespace

TEST(Scenario, KiaFig3HasThePapersNoises) {
  const io::Scenario s = io::load_scenario(config("kia_fig3.yaml"));
  EXPECT_EQ(s.name, "kia_fig3");
  EXPECT_DOUBLE_EQ(s.dt, 0.1);
  EXPECT_EQ(s.num_steps, 3000);
  ASSERT_EQ(s.robot_ids(), (std::vector<int>{1, 2, 3}));
  const double turn[] = {1.0, 1.0, 0.5};
  const double rp[3][3] = {{0.05, 0.05, 1.0}, {0.05, 0.05, 2.0}, {0.07, 0.07, 1.5}};
  for (int i = 0; i < 3; ++i) {
    const io::RobotConfig& r = s.robot(i + 1);
    EXPECT_DOUBLE_EQ(r.odometry_noise.speed_fraction, 0.1);
    EXPECT_DOUBLE_EQ(r.odometry_noise.turn_rate_sigma, deg2rad(turn[i]));
    const Eigen::VectorXd& sig = r.sensor_noise.at(MeasurementKind::RelativePose);
    EXPECT_DOUBLE_EQ(sig(0), rp[i][0]);
    EXPECT_DOUBLE_EQ(sig(1), rp[i][1]);
    EXPECT_DOUBLE_EQ(sig(2), deg2rad(rp[i][2]));
  }
  EXPECT_EQ(s.robot(1).sensor_noise.at(MeasurementKind::AbsolutePosition), Eigen::Vector2d(0.1, 0.1));
  ASSERT_EQ(s.schedule.size(), 3u);
  // [10, 90) s -> steps 100..899; [90, 110) -> 900..1099; [190, 240) -> 1900..2399.
  EXPECT_EQ(s.schedule[0].first_step, 100);
  EXPECT_EQ(s.schedule[0].end_step, 900);
  EXPECT_EQ(s.schedule[1].first_step, 900);
  EXPECT_EQ(s.schedule[1].end_step, 1100);
  EXPECT_EQ(s.schedule[2].kind, MeasurementKind::AbsolutePosition);
  EXPECT_EQ(s.schedule[2].first_step, 1900);
  EXPECT_EQ(s.schedule[2].end_step, 2400);
  EXPECT_DOUBLE_EQ(s.robot(2).initial_pose.z(), deg2rad(30.0));
}

TEST(Scenario, KiaFig7AlternatesEvery50s) {
  const io::Scenario s = io::load_scenario(config("kia_fig7.yaml"));
  ASSERT_EQ(s.schedule.size(), 1u);
  const io::ScheduleEntry& e = s.schedule[0];
  EXPECT_EQ(e.observer, 3);
  EXPECT_EQ(e.targets, (std::vector<int>{1, 2}));
  ASSERT_TRUE(e.alternate_steps.has_value());
  EXPECT_EQ(*e.alternate_steps, 500);
  EXPECT_EQ(e.end_step, s.num_steps + 1);  // open-ended
  EXPECT_EQ(e.targets_at(99), std::vector<int>{});
  EXPECT_EQ(e.targets_at(100), std::vector<int>{1});
  EXPECT_EQ(e.targets_at(599), std::vector<int>{1});
  EXPECT_EQ(e.targets_at(600), std::vector<int>{2});
  EXPECT_EQ(e.targets_at(1100), std::vector<int>{1});
  EXPECT_EQ(s.algorithm_options.at("ci_weight"), "optimize");
  EXPECT_EQ(s.algorithm_options.at("monte_carlo_runs"), 50);
}

TEST(Scenario, Random8RobotsParses) {
  const io::Scenario s = io::load_scenario(config("random_8robots.yaml"));
  EXPECT_EQ(s.robots.size(), 8u);
  ASSERT_EQ(s.random_graphs.size(), 1u);
  EXPECT_EQ(s.random_graphs[0].observers.size(), 8u);
  EXPECT_EQ(s.random_graphs[0].kinds.size(), 5u);
  ASSERT_TRUE(s.robot(8).leave_at.has_value());
  EXPECT_DOUBLE_EQ(*s.robot(8).leave_at, 30.0);
  EXPECT_EQ(s.landmarks.size(), 2u);
  EXPECT_DOUBLE_EQ(s.landmark(101).sigma, 0.02);
  int absolute = 0;
  for (const auto& e : s.schedule) absolute += e.kind == MeasurementKind::AbsolutePosition;
  EXPECT_EQ(absolute, 2);
  EXPECT_EQ(io::to_json(s)["robots"].size(), 8u);
}

TEST(Scenario, PeriodAndWindowToSteps) {
  const io::Scenario s = io::parse_scenario(R"(
name: p
seed: 1
dt: 0.05
duration: 10
robots:
  - {id: 4, initial_pose: {x: 0, y: 0, heading_deg: 180}, motion: {type: constant, speed: 0, turn_rate_deg: 0},
     odometry_noise: {turn_rate_deg: 1}, measurement_noise: {absolute_position: {x: 1, y: 2}}}
schedule:
  - {observer: 4, kind: absolute_position, from: 0.3, to: 1.0, period: 0.2}
algorithm: ci
algorithm_options: {ci_weight: 0.5, nested: {a: [1, "2"]}}
)",
                                          "inline.yaml");
  const io::ScheduleEntry& e = s.schedule[0];
  EXPECT_EQ(e.first_step, 6);
  EXPECT_EQ(e.end_step, 20);
  EXPECT_EQ(e.period_steps, 4);
  std::vector<long> active;
  for (long k = 0; k <= s.num_steps; ++k)
    if (e.active_at(k)) active.push_back(k);
  EXPECT_EQ(active, (std::vector<long>{6, 10, 14, 18}));
  EXPECT_DOUBLE_EQ(s.robot(4).initial_pose.z(), models::kPi);  // 180 deg wraps to +pi
  EXPECT_EQ(s.algorithm, "ci");
  EXPECT_DOUBLE_EQ(s.algorithm_options.at("ci_weight").get<double>(), 0.5);
  EXPECT_EQ(s.algorithm_options.at("nested").at("a")[1], "2");  // quoted stays a string
  EXPECT_EQ(s.initial_estimate, "sampled");
}
