// Every measurement model (Kia et al. (3), Jacobians of (6)) against independent references:
// central differences through the wrapped residual, and closed-form geometry.
#include <gtest/gtest.h>

#include "coopnav/models/angles.hpp"
#include "coopnav/models/jacobian_check.hpp"
#include "coopnav/models/measurement_models.hpp"
#include "coopnav/models/pose2.hpp"
#include "coopnav/models/random.hpp"

using namespace coopnav::models;

namespace {
constexpr double kTol = 1e-6;

struct Case {
  Eigen::VectorXd x_a, x_b;
};

void check_model(const MeasurementModel& model, const Eigen::VectorXd& x_a, const Eigen::VectorXd& x_b) {
  const std::string name = to_string(model.kind());
  Eigen::MatrixXd ja, jb;
  const Eigen::VectorXd h = model.predict(x_a, &x_b, &ja, &jb);
  ASSERT_EQ(h.size(), model.dim()) << name;
  const auto opts = JacobianCheckOptions{}.with_difference(
      [&](const Eigen::VectorXd& a, const Eigen::VectorXd& b) { return model.residual(a, b); });
  const auto ra = test_jacobian(name + " d_h_d_xa", ja, [&](const Eigen::VectorXd& x) { return model.predict(x, &x_b); },
                                x_a, opts);
  EXPECT_TRUE(ra.ok(kTol)) << ra.report;
  if (is_relative(model.kind())) {
    const auto rb = test_jacobian(name + " d_h_d_xb", jb,
                                  [&](const Eigen::VectorXd& x) { return model.predict(x_a, &x); }, x_b, opts);
    EXPECT_TRUE(rb.ok(kTol)) << rb.report;
  } else {
    EXPECT_EQ(jb.cols(), 0) << name << ": absolute kinds have no x_b Jacobian";
    EXPECT_EQ(jb.rows(), model.dim()) << name;
  }
}

std::vector<Case> random_cases(std::uint64_t seed, int n) {
  Rng rng(seed);
  std::vector<Case> cases;
  for (int i = 0; i < n; ++i) {
    Case c{make_pose(rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-kPi, kPi)),
           make_pose(rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-kPi, kPi))};
    if ((position_of(c.x_a) - position_of(c.x_b)).norm() < 0.3) continue;  // range/bearing singular at 0
    cases.push_back(c);
  }
  return cases;
}
}  // namespace

TEST(MeasurementKind, NamesRoundTrip) {
  for (MeasurementKind k : all_measurement_kinds()) {
    EXPECT_EQ(measurement_kind_from_string(to_string(k)), k);
  }
  EXPECT_STREQ(to_string(MeasurementKind::RelativePose), "relative_pose");
  EXPECT_STREQ(to_string(MeasurementKind::KnownLandmark), "known_landmark");
  EXPECT_EQ(all_measurement_kinds().size(), 7u);
}

TEST(MeasurementKind, UnknownNameThrowsNamingIt) {
  try {
    measurement_kind_from_string("relativ_pose");
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'relativ_pose'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("relative_pose"), std::string::npos) << e.what();
  }
}

TEST(MeasurementKind, RelativeAndDims) {
  EXPECT_TRUE(is_relative(MeasurementKind::RelativePose));
  EXPECT_TRUE(is_relative(MeasurementKind::RelativePosition));
  EXPECT_TRUE(is_relative(MeasurementKind::Range));
  EXPECT_TRUE(is_relative(MeasurementKind::Bearing));
  EXPECT_TRUE(is_relative(MeasurementKind::RangeBearing));
  EXPECT_FALSE(is_relative(MeasurementKind::AbsolutePosition));
  EXPECT_FALSE(is_relative(MeasurementKind::KnownLandmark));
  const std::vector<int> dims = {3, 2, 1, 1, 2, 2, 2};
  for (std::size_t i = 0; i < dims.size(); ++i) {
    const MeasurementKind k = all_measurement_kinds()[i];
    EXPECT_EQ(measurement_dim(k), dims[i]) << to_string(k);
    EXPECT_EQ(make_measurement_model(k)->dim(), dims[i]) << to_string(k);
    EXPECT_EQ(make_measurement_model(k)->kind(), k);
  }
}

TEST(MeasurementModels, AllJacobiansMatchCentralDifferences) {
  const auto cases = random_cases(7, 60);
  ASSERT_GT(cases.size(), 40u);
  for (MeasurementKind k : all_measurement_kinds()) {
    const auto model = make_measurement_model(k, Eigen::Vector2d(1.5, -2.5));
    for (const auto& c : cases) check_model(*model, c.x_a, c.x_b);
  }
}

TEST(MeasurementModels, JacobiansNearAngleWrap) {
  // Headings at +-pi, relative heading phi_b - phi_a near +-pi, and bearings near +-pi (target behind a).
  const std::vector<Case> cases = {
      {make_pose(0, 0, kPi), make_pose(1, 0.5, -kPi + 1e-8)},
      {make_pose(0, 0, kPi - 1e-8), make_pose(2, 1, -1e-8)},          // phi_b - phi_a ~ -pi
      {make_pose(0, 0, 0.0), make_pose(-3, 1e-8, 0.2)},                // bearing ~ +-pi
      {make_pose(1, 1, -kPi + 1e-9), make_pose(3, 1 - 1e-9, kPi)},     // bearing ~ +-pi from a heading of -pi
      {make_pose(0, 0, kPi / 2), make_pose(0, -2, -kPi / 2 + 1e-9)},  // b behind a, relative heading ~ +-pi
  };
  for (MeasurementKind k : all_measurement_kinds()) {
    const auto model = make_measurement_model(k, Eigen::Vector2d(-4.0, 1e-8));  // landmark behind: bearing ~ pi
    for (const auto& c : cases) check_model(*model, c.x_a, c.x_b);
  }
}

TEST(MeasurementModels, GeometryMatchesClosedForm) {
  // b at (1, 1) with heading 0; a at the origin facing +y (pi/2): b is at (1, -1) in a's frame (right, ahead).
  const Eigen::VectorXd x_a = make_pose(0, 0, kPi / 2), x_b = make_pose(1, 1, 0);
  const Eigen::VectorXd rp = RelativePoseModel().predict(x_a, &x_b);
  EXPECT_NEAR(rp(0), 1.0, 1e-15);
  EXPECT_NEAR(rp(1), -1.0, 1e-15);
  EXPECT_NEAR(rp(2), -kPi / 2, 1e-15);
  EXPECT_NEAR(RangeModel().predict(x_a, &x_b)(0), std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(BearingModel().predict(x_a, &x_b)(0), -kPi / 4, 1e-15);
  const Eigen::VectorXd ap = AbsolutePositionModel().predict(x_b, nullptr);
  EXPECT_EQ(ap, Eigen::Vector2d(1, 1));
  const Eigen::VectorXd lm = KnownLandmarkModel(Eigen::Vector2d(1, 1)).predict(x_a, nullptr);
  EXPECT_NEAR(lm(0), std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(lm(1), -kPi / 4, 1e-15);
}

TEST(MeasurementModels, LandmarkJacobianMatchesCentralDifferences) {
  Rng rng(99);
  for (int i = 0; i < 40; ++i) {
    const Eigen::VectorXd x_a = make_pose(rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-kPi, kPi));
    Eigen::Vector2d l(rng.uniform(-3, 3), rng.uniform(-3, 3));
    if ((l - position_of(x_a)).norm() < 0.3) continue;
    const KnownLandmarkModel model(l);
    const auto r = test_jacobian(
        "d_h_d_landmark", model.d_h_d_landmark(x_a),
        [&](const Eigen::VectorXd& lv) { return KnownLandmarkModel(Eigen::Vector2d(lv)).predict(x_a, nullptr); },
        Eigen::VectorXd(l),
        JacobianCheckOptions{}.with_difference(
            [&](const Eigen::VectorXd& a, const Eigen::VectorXd& b) { return model.residual(a, b); }));
    EXPECT_TRUE(r.ok(kTol)) << r.report;
  }
  // Near the wrap: landmark straight behind the robot.
  const Eigen::VectorXd x_a = make_pose(0, 0, 0);
  const KnownLandmarkModel model(Eigen::Vector2d(-2.0, 0.0));
  const auto r = test_jacobian(
      "d_h_d_landmark near pi", model.d_h_d_landmark(x_a),
      [&](const Eigen::VectorXd& lv) { return KnownLandmarkModel(Eigen::Vector2d(lv)).predict(x_a, nullptr); },
      Eigen::VectorXd(Eigen::Vector2d(-2.0, 0.0)),
      JacobianCheckOptions{}.with_difference(
          [&](const Eigen::VectorXd& a, const Eigen::VectorXd& b) { return model.residual(a, b); }));
  EXPECT_TRUE(r.ok(kTol)) << r.report;
}

TEST(MeasurementModels, LandmarkEffectiveNoiseMatchesSampledLandmark) {
  // R_eff = R + J_l Sigma_l J_l^T compared with the sample covariance of h(x_a, l + dl), dl ~ N(0, Sigma_l).
  const Eigen::VectorXd x_a = make_pose(0.5, -0.2, 0.3);
  const Eigen::Vector2d l(4.0, 3.0);
  const KnownLandmarkModel model(l);
  Eigen::Matrix2d sigma_l;
  sigma_l << 0.01, 0.002, 0.002, 0.005;
  const Eigen::MatrixXd r_eff = model.effective_noise(x_a, Eigen::Matrix2d::Zero(), sigma_l);
  Rng rng(4242);
  const int n = 200000;
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  const Eigen::VectorXd h0 = model.predict(x_a, nullptr);
  for (int i = 0; i < n; ++i) {
    const Eigen::VectorXd e = model.residual(
        KnownLandmarkModel(l + Eigen::Vector2d(rng.gaussian(sigma_l))).predict(x_a, nullptr), h0);
    cov += e * e.transpose();
  }
  cov /= n;
  // Sampling error of a variance ~ sqrt(2/n) relative; small nonlinearity at 5 m range.
  EXPECT_NEAR(cov(0, 0) / r_eff(0, 0), 1.0, 0.02);
  EXPECT_NEAR(cov(1, 1) / r_eff(1, 1), 1.0, 0.02);
  EXPECT_NEAR(cov(0, 1), r_eff(0, 1), 0.02 * std::sqrt(r_eff(0, 0) * r_eff(1, 1)));
}

TEST(MeasurementModels, ResidualWrapsAngleComponentsOnly) {
  Eigen::VectorXd z(3), h(3);
  z << 10.0, -10.0, kPi - 0.05;
  h << 3.0, 4.0, -kPi + 0.05;
  const Eigen::VectorXd r = RelativePoseModel().residual(z, h);
  EXPECT_DOUBLE_EQ(r(0), 7.0);
  EXPECT_DOUBLE_EQ(r(1), -14.0);  // positions are never wrapped
  EXPECT_NEAR(r(2), -0.1, 1e-12);
  Eigen::VectorXd zb(1), hb(1);
  zb << -kPi + 0.01;
  hb << kPi - 0.01;
  EXPECT_NEAR(BearingModel().residual(zb, hb)(0), 0.02, 1e-12);
  Eigen::VectorXd zr(2), hr(2);
  zr << 7.0, 3.0;
  hr << 0.5, -3.0;  // range 6.5 stays 6.5 (> pi, not an angle); bearing 6.0 wraps to 6 - 2 pi
  const Eigen::VectorXd rr = RangeBearingModel().residual(zr, hr);
  EXPECT_DOUBLE_EQ(rr(0), 6.5);
  EXPECT_NEAR(rr(1), 6.0 - 2 * kPi, 1e-12);
  const Eigen::VectorXd ra = AbsolutePositionModel().residual(zr, hr);
  EXPECT_DOUBLE_EQ(ra(1), 6.0);
}

TEST(Angles, WrapIsHalfOpenAndIdempotent) {
  EXPECT_DOUBLE_EQ(wrap_angle(kPi), kPi);
  EXPECT_DOUBLE_EQ(wrap_angle(-kPi), kPi);
  EXPECT_NEAR(wrap_angle(3 * kPi + 0.1), -kPi + 0.1, 1e-12);
  EXPECT_NEAR(wrap_angle(-7.0), -7.0 + 2 * kPi, 1e-12);
  Rng rng(5);
  for (int i = 0; i < 1000; ++i) {
    const double a = rng.uniform(-100, 100);
    const double w = wrap_angle(a);
    EXPECT_GT(w, -kPi);
    EXPECT_LE(w, kPi);
    EXPECT_EQ(wrap_angle(w), w);
    EXPECT_NEAR(std::cos(w), std::cos(a), 1e-12);
    EXPECT_NEAR(std::sin(w), std::sin(a), 1e-12);
  }
}
