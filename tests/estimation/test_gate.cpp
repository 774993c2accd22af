// The chi-square gate's lockout bookkeeping and its recovery rule (estimation/common.hpp, GateRecoveryOptions),
// against schedules worked out by hand and a closed-form inflation; and the rule inside the centralized filter:
// the extra noise lands on the observer's own block P^a only.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>

#include "coopnav/estimation/centralized_ekf.hpp"
#include "coopnav/estimation/common.hpp"
#include "coopnav/models/measurement_models.hpp"
#include "coopnav/models/pose2.hpp"
#include "coopnav/models/unicycle.hpp"

using namespace coopnav;
using namespace coopnav::estimation;

namespace {

GateOptions options(double after_s, int min_rejections) {
  GateOptions o;
  o.enabled = true;
  o.recovery.enabled = true;
  o.recovery.after_s = after_s;
  o.recovery.min_rejections = min_rejections;
  o.recovery.position_sigma_max = 0.5;
  o.recovery.heading_sigma_max = 1.0;
  return o;
}

// A one-dimensional reading of the heading: S = s, H_own = [0 0 1]; mahalanobis2 = r^2 / s.
struct Reading {
  Eigen::MatrixXd S{Eigen::MatrixXd::Constant(1, 1, 0.01)};
  Eigen::VectorXd r{Eigen::VectorXd::Constant(1, 1.0)};
  Eigen::MatrixXd H{(Eigen::MatrixXd(1, 3) << 0, 0, 1).finished()};
  OwnReading own() const { return {S, r, H, r.squaredNorm() / S(0, 0)}; }
};
const Reading kBad;  // 100 > chi2_1(0.997) = 8.8: rejected
Reading good() {
  Reading g;
  g.r(0) = 0.05;  // 0.25: accepted
  return g;
}

}  // namespace

TEST(GateRecovery, EventsFireAfterTheBoundAndTheCountAndRepeat) {
  Gate gate(options(5.0, 3));
  EXPECT_TRUE(gate.accept(good().own(), 1, 0, 0.0));
  // Rejections at 1, 2, 3 s: 2 s of lockout, no event.
  for (double t : {1.0, 2.0, 3.0}) EXPECT_FALSE(gate.accept(kBad.own(), 1, static_cast<long>(t), t));
  EXPECT_TRUE(gate.recovery_events().empty());
  // Another robot's readings belong to that robot alone (its event comes at 9 s, see the end).
  for (double t : {1.0, 2.0, 3.0}) EXPECT_FALSE(gate.accept(kBad.own(), 2, static_cast<long>(t), t));
  // 6.5 s: 5.5 s since the first rejection, 4 rejections: an event.
  EXPECT_FALSE(gate.accept(kBad.own(), 1, 6, 6.5));
  ASSERT_EQ(gate.recovery_events().size(), 1u);
  EXPECT_EQ(gate.recovery_events()[0].robot, 1);
  EXPECT_DOUBLE_EQ(gate.recovery_events()[0].t, 6.5);
  EXPECT_DOUBLE_EQ(gate.recovery_events()[0].locked_s, 5.5);
  EXPECT_EQ(gate.recovery_events()[0].rejected, 4);
  Eigen::MatrixXd Q;
  EXPECT_TRUE(gate.take_recovery_noise(1, 3, &Q));
  EXPECT_FALSE(gate.take_recovery_noise(1, 3, &Q));  // once per event
  EXPECT_FALSE(gate.take_recovery_noise(3, 3, &Q));  // a robot that never saw anything
  // Still locked out: the next event needs another 5 s and 3 rejections from the last one.
  EXPECT_FALSE(gate.accept(kBad.own(), 1, 7, 7.0));
  EXPECT_FALSE(gate.accept(kBad.own(), 1, 12, 11.4));  // 4.9 s since the event
  EXPECT_EQ(gate.by_observer().at(1).recovery_events, 1);
  EXPECT_FALSE(gate.accept(kBad.own(), 2, 9, 9.0));    // robot 2: 8 s, 4 rejections
  EXPECT_FALSE(gate.accept(kBad.own(), 1, 12, 11.6));  // 5.1 s, 3 rejections
  EXPECT_EQ(gate.by_observer().at(1).recovery_events, 2);
  EXPECT_DOUBLE_EQ(gate.by_observer().at(1).longest_lockout_s, 10.6);
  // An accepted reading ends the stretch; a new one starts from zero.
  EXPECT_TRUE(gate.accept(good().own(), 1, 13, 13.0));
  for (double t : {14.0, 15.0, 18.0}) EXPECT_FALSE(gate.accept(kBad.own(), 1, static_cast<long>(t), t));
  const auto& s = gate.by_observer().at(1);
  EXPECT_EQ(s.recovery_events, 2);
  EXPECT_EQ(s.accepted, 2);
  EXPECT_EQ(s.rejected, 10);
  EXPECT_DOUBLE_EQ(s.longest_lockout_s, 10.6);
  EXPECT_EQ(gate.by_observer().at(2).recovery_events, 1);
  EXPECT_EQ(gate.rejections(), 14);
  ASSERT_EQ(gate.recovery_events().size(), 3u);
  EXPECT_EQ(gate.recovery_events()[1].robot, 2);
}

TEST(GateRecovery, TheCountMattersAsWellAsTheTime) {
  Gate gate(options(1.0, 5));
  for (double t : {0.0, 10.0, 20.0, 30.0}) EXPECT_FALSE(gate.accept(kBad.own(), 1, 0, t));
  EXPECT_TRUE(gate.recovery_events().empty());  // 30 s but only 4 readings
  EXPECT_FALSE(gate.accept(kBad.own(), 1, 0, 31.0));
  EXPECT_EQ(gate.recovery_events().size(), 1u);
}

TEST(GateRecovery, OffMeansNoEventsAndAPlainGateKeepsNoBookkeeping) {
  GateOptions o = options(1.0, 1);
  o.recovery.enabled = false;
  Gate gate(o);
  for (int k = 0; k < 50; ++k) EXPECT_FALSE(gate.accept(kBad.own(), 1, k, k));
  EXPECT_TRUE(gate.recovery_events().empty());
  EXPECT_DOUBLE_EQ(gate.by_observer().at(1).longest_lockout_s, 49.0);  // the stretch is still measured
  Gate plain(options(1.0, 1));
  for (int k = 0; k < 50; ++k) EXPECT_FALSE(plain.accept(100.0, 1));  // not an observer's own reading
  EXPECT_TRUE(plain.by_observer().empty());
  EXPECT_EQ(plain.rejections(), 50);
}

// One heading-like reading: m2(alpha) = r^2 / (s + alpha h^2) = 1 gives alpha = (r^2 - s) / h^2 in closed form.
TEST(GateRecovery, TheInflationMakesTheLastRejectedReadingTypical) {
  const GateOptions o = options(1.0, 1);
  Gate gate(o);
  Reading z;
  z.r(0) = 0.6;  // rejected: 36 > 8.8
  EXPECT_FALSE(gate.accept(z.own(), 1, 0, 0.0));
  EXPECT_FALSE(gate.accept(z.own(), 1, 1, 1.0));
  ASSERT_EQ(gate.recovery_events().size(), 1u);
  const double h2 = o.recovery.heading_sigma_max * o.recovery.heading_sigma_max;
  const double alpha = (0.36 - 0.01) / h2;
  EXPECT_NEAR(gate.recovery_events()[0].alpha, alpha, 1e-12);
  EXPECT_NEAR(gate.recovery_events()[0].heading_sigma, std::sqrt(alpha) * o.recovery.heading_sigma_max, 1e-12);
  Eigen::MatrixXd Q;
  ASSERT_TRUE(gate.take_recovery_noise(1, 3, &Q));
  Eigen::MatrixXd expected = Eigen::MatrixXd::Zero(3, 3);
  expected(models::Pose2Layout::kX, models::Pose2Layout::kX) = alpha * 0.25;  // position_sigma_max 0.5
  expected(models::Pose2Layout::kY, models::Pose2Layout::kY) = alpha * 0.25;
  expected(models::Pose2Layout::kPhi, models::Pose2Layout::kPhi) = alpha * h2;
  EXPECT_LT((Q - expected).norm(), 1e-12);

  // Two dimensions, a general H: at the returned alpha, r^T (S + alpha H D H^T)^-1 r = n_z = 2.
  const Eigen::Matrix3d D = Eigen::Vector3d(0.25, 0.25, h2).asDiagonal();
  Eigen::MatrixXd S(2, 2), H(2, 3);
  S << 0.02, 0.001, 0.001, 0.0004;
  H << -0.8, -0.6, 0.0, 0.3, -0.4, -1.0;
  const Eigen::Vector2d r2(0.3, 0.5);
  const Eigen::VectorXd r(r2);
  const double a = Gate::recovery_fraction({S, r, H, 0.0}, D);
  ASSERT_GT(a, 0.0);
  ASSERT_LT(a, 1.0);
  EXPECT_NEAR(r.dot((S + a * H * D * H.transpose()).inverse() * r), 2.0, 1e-9);
  // Beyond the cap: alpha = 1.
  const Eigen::VectorXd far = 100.0 * r;
  EXPECT_DOUBLE_EQ(Gate::recovery_fraction({S, far, H, 0.0}, D), 1.0);
}

TEST(GateRecovery, BadOptionsNameTheKey) {
  const auto error_of = [](GateRecoveryOptions o) -> std::string {
    try {
      validate(o);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  GateRecoveryOptions o;
  EXPECT_EQ(error_of(o), "");
  o.after_s = -1.0;
  EXPECT_NE(error_of(o).find("gate.recovery.after_s"), std::string::npos);
  o.after_s = std::nan("");
  EXPECT_NE(error_of(o).find("gate.recovery.after_s"), std::string::npos);
  o = {};
  o.min_rejections = 0;
  EXPECT_NE(error_of(o).find("gate.recovery.min_rejections"), std::string::npos);
  o = {};
  o.heading_sigma_max = INFINITY;
  EXPECT_NE(error_of(o).find("gate.recovery.heading_sigma_max"), std::string::npos);
  o = {};
  o.position_sigma_max = -0.1;
  EXPECT_NE(error_of(o).find("gate.recovery.position_sigma_max"), std::string::npos);
}

// In the centralized filter the recovery noise is (16b)-like process noise of the observer alone: against the same
// filter without the rule, after the event P differs by exactly Q_extra on the observer's block, nowhere else.
TEST(GateRecovery, CentralizedAddsTheNoiseToTheObserversBlockOnly) {
  auto motion = std::make_shared<models::Unicycle>();
  std::vector<RobotInit> robots;
  for (int id : {1, 2}) {
    RobotInit r;
    r.id = id;
    r.motion = motion;
    r.x0 = models::make_pose(id, 0.0, 0.0);
    r.P0 = Eigen::Vector3d(1e-4, 1e-4, 1e-4).asDiagonal();
    robots.push_back(r);
  }
  GateOptions on = options(0.1, 2), off = on;
  off.recovery.enabled = false;
  const auto landmark = models::make_measurement_model(models::MeasurementKind::KnownLandmark, Eigen::Vector2d(5, 0));
  const auto relative = models::make_measurement_model(models::MeasurementKind::RangeBearing);
  // Steps 1, 2: robot 1 reads the landmark at a bearing 1 rad off what its estimate predicts (rejected: the event
  // fires at step 2, 0.1 s and 2 rejections); robot 2 reads robot 1 as predicted (accepted: the robots are
  // correlated). Step 3: compare right after the propagation that takes the event's noise.
  CentralizedEkf c(robots, 0, 0.0, on), e(robots, 0, 0.0, off);
  Eigen::MatrixXd diff;
  for (long k = 1; k <= 3; ++k) {
    for (int id : {1, 2}) {
      models::OdometrySample u;
      u.step = k;
      u.t = 0.1 * static_cast<double>(k);
      u.robot = id;
      u.u = models::make_unicycle_input(0.0, 0.0);
      u.Q = Eigen::Vector2d(1e-4, 1e-4).asDiagonal();
      c.propagate(u);
      e.propagate(u);
    }
    if (k == 3) {
      diff = c.joint_P() - e.joint_P();
      break;
    }
    models::MeasurementSample z;
    z.step = k;
    z.t = 0.1 * static_cast<double>(k);
    z.observer = 1;
    z.target = 6;
    z.kind = models::MeasurementKind::KnownLandmark;
    z.z = Eigen::Vector2d(4.0, 1.0);
    z.R = Eigen::Vector2d(1e-4, 1e-4).asDiagonal();
    z.landmark_position = Eigen::Vector2d(5, 0);
    EXPECT_FALSE(c.update(z, *landmark));
    EXPECT_FALSE(e.update(z, *landmark));
    models::MeasurementSample y = z;
    y.observer = 2;
    y.target = 1;
    y.kind = models::MeasurementKind::RangeBearing;
    y.z = Eigen::Vector2d(1.0, M_PI);
    y.landmark_position.setZero();
    EXPECT_TRUE(c.update(y, *relative));
    EXPECT_TRUE(e.update(y, *relative));
  }
  ASSERT_EQ(c.gate().recovery_events().size(), 1u);
  EXPECT_TRUE(e.gate().recovery_events().empty());
  const auto& ev = c.gate().recovery_events().at(0);
  EXPECT_EQ(ev.robot, 1);
  EXPECT_EQ(ev.step, 2);
  const Eigen::Matrix3d Q = Eigen::Vector3d(ev.position_sigma * ev.position_sigma, ev.position_sigma * ev.position_sigma,
                                            ev.heading_sigma * ev.heading_sigma).asDiagonal();
  EXPECT_GT(ev.heading_sigma, 0.1);  // sized to the 1 rad bearing error
  EXPECT_LT((diff.topLeftCorner(3, 3) - Q).norm(), 1e-12);
  EXPECT_LT(diff.topRightCorner(3, 3).norm(), 1e-15);     // P_12 untouched
  EXPECT_LT(diff.bottomRightCorner(3, 3).norm(), 1e-15);  // P_2 untouched
}
