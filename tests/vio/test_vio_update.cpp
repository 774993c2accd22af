// The variable-ordered EKF update (state_helper.hpp) against an independent reference: the full-state Jacobian
// (zeros outside the listed blocks) and the textbook dense EKF with explicit matrices, K = P H^T (H P H^T + R)^-1,
// P <- (I - K H) P, x <- x (+) K r. Also: agreement with the whole-state ekf_update for R = sigma2 I, the error
// cases (state untouched), symmetry and positive semi-definiteness of P, and the block helpers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include "coopnav/models/random.hpp"
#include "coopnav/vio/state.hpp"
#include "coopnav/vio/state_helper.hpp"
#include "vio_random.hpp"

using namespace coopnav;
using namespace coopnav::vio;
using vio_test::randn;

namespace {

// Random SPD matrix with a spread of scales (D A A^T D + floor), well enough conditioned for 1e-12 agreement.
Eigen::MatrixXd random_spd(models::Rng& rng, int n, double floor) {
  const Eigen::MatrixXd A = randn(rng, n, n);
  Eigen::VectorXd d(n);
  for (int i = 0; i < n; ++i) d(i) = rng.uniform(0.2, 1.0);
  Eigen::MatrixXd P = d.asDiagonal() * (A * A.transpose() / n) * d.asDiagonal();
  P.diagonal().array() += floor;
  return P;
}

JplQuat random_quat(models::Rng& rng) {
  return rot_to_jpl(exp_so3(Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal())));
}

// Three cameras: all calibration online, no time offset, all fixed; five clones; a random mean and SPD P.
State make_state(models::Rng& rng) {
  ImuState imu;
  imu.q_I_G = random_quat(rng);
  imu.p_G_I = randn(rng, 3, 1);
  imu.v_G_I = randn(rng, 3, 1);
  imu.b_g = 0.01 * randn(rng, 3, 1);
  imu.b_a = 0.1 * randn(rng, 3, 1);
  CameraOptions no_dt, fixed;
  no_dt.estimate_time_offset = false;
  fixed.estimate_time_offset = fixed.estimate_extrinsics = fixed.estimate_intrinsics = false;
  std::vector<CameraCalib> cams(3);
  for (auto& c : cams) {
    c.t_offset = 0.01 * rng.normal();
    c.q_C_I = random_quat(rng);
    c.p_C_I = 0.1 * randn(rng, 3, 1);
  }
  State s(1.0, imu, cams, {CameraOptions{}, no_dt, fixed});
  for (int k = 0; k < 5; ++k) {
    Clone c;
    c.t_cam = 0.5 + 0.05 * k;
    c.q_I_G = c.q_I_G_fej = random_quat(rng);
    c.p_G_I = c.p_G_I_fej = randn(rng, 3, 1);
    s.clones.push_back(c);
  }
  s.P = random_spd(rng, s.size(), 1e-2);
  return s;
}

// x_a (-) x_b in the error-state ordering (orientations by jpl_error, the rest by subtraction).
Eigen::VectorXd boxminus(const State& a, const State& b) {
  Eigen::VectorXd d = Eigen::VectorXd::Zero(a.size());
  d.segment<3>(State::kTheta) = jpl_error(a.imu.q_I_G, b.imu.q_I_G);
  d.segment<3>(State::kPos) = a.imu.p_G_I - b.imu.p_G_I;
  d.segment<3>(State::kVel) = a.imu.v_G_I - b.imu.v_G_I;
  d.segment<3>(State::kBg) = a.imu.b_g - b.imu.b_g;
  d.segment<3>(State::kBa) = a.imu.b_a - b.imu.b_a;
  for (int c = 0; c < a.num_cams(); ++c) {
    if (a.time_offset_index(c) >= 0) d(a.time_offset_index(c)) = a.cams[c].t_offset - b.cams[c].t_offset;
    if (const int i = a.extrinsics_index(c); i >= 0) {
      d.segment<3>(i) = jpl_error(a.cams[c].q_C_I, b.cams[c].q_C_I);
      d.segment<3>(i + 3) = a.cams[c].p_C_I - b.cams[c].p_C_I;
    }
    if (a.intrinsics_index(c) >= 0) d.segment<8>(a.intrinsics_index(c)) = a.cams[c].zeta - b.cams[c].zeta;
  }
  for (int k = 0; k < static_cast<int>(a.clones.size()); ++k) {
    d.segment<3>(a.clone_index(k)) = jpl_error(a.clones[k].q_I_G, b.clones[k].q_I_G);
    d.segment<3>(a.clone_index(k) + 3) = a.clones[k].p_G_I - b.clones[k].p_G_I;
  }
  return d;
}

// Bit-for-bit equality of mean and covariance (the state must be untouched after a rejected update).
bool identical(const State& a, const State& b) {
  bool same = a.P.rows() == b.P.rows() && a.P.cols() == b.P.cols() && (a.P.array() == b.P.array()).all();
  same = same && a.imu.q_I_G == b.imu.q_I_G && a.imu.p_G_I == b.imu.p_G_I && a.imu.v_G_I == b.imu.v_G_I &&
         a.imu.b_g == b.imu.b_g && a.imu.b_a == b.imu.b_a;
  for (int c = 0; c < a.num_cams(); ++c)
    same = same && a.cams[c].t_offset == b.cams[c].t_offset && a.cams[c].q_C_I == b.cams[c].q_C_I &&
           a.cams[c].p_C_I == b.cams[c].p_C_I && a.cams[c].zeta == b.cams[c].zeta;
  for (std::size_t k = 0; k < a.clones.size(); ++k)
    same = same && a.clones[k].q_I_G == b.clones[k].q_I_G && a.clones[k].p_G_I == b.clones[k].p_G_I;
  return same;
}

int total_size(const std::vector<StateVariable>& order) {
  int t = 0;
  for (const auto& v : order) t += v.size;
  return t;
}

// H_full: the columns of H_small placed at the variables of `order`, zeros elsewhere.
Eigen::MatrixXd full_jacobian(const State& s, const std::vector<StateVariable>& order, const Eigen::MatrixXd& H) {
  Eigen::MatrixXd H_full = Eigen::MatrixXd::Zero(H.rows(), s.size());
  int col = 0;
  for (const auto& v : order) {
    H_full.middleCols(v.offset, v.size) = H.middleCols(col, v.size);
    col += v.size;
  }
  return H_full;
}

// The textbook dense EKF update with explicit matrices (the independent reference).
void dense_reference_update(State& s, const Eigen::MatrixXd& H_full, const Eigen::VectorXd& r,
                            const Eigen::MatrixXd& R) {
  const Eigen::MatrixXd S = H_full * s.P * H_full.transpose() + R;
  const Eigen::MatrixXd K = s.P * H_full.transpose() * S.inverse();
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(s.size(), s.size());
  const Eigen::VectorXd dx = K * r;
  s.P = ((I - K * H_full) * s.P).eval();
  s.boxplus(dx);
}

double rel_max(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(1.0, b.cwiseAbs().maxCoeff());
}

// A shuffled, non-empty subset of the blocks and of some of their parts (never overlapping).
std::vector<StateVariable> random_order(models::Rng& rng, const State& s) {
  std::vector<StateVariable> pool = all_variables(s);
  // Split the IMU block into pose / velocity / biases half of the time (finer, still disjoint variables).
  if (rng.bernoulli(0.5)) {
    pool.erase(pool.begin());
    pool.push_back(imu_pose_variable(s));
    pool.push_back(imu_velocity_variable(s));
    pool.push_back(imu_bias_variable(s));
  }
  for (std::size_t i = pool.size(); i > 1; --i) std::swap(pool[i - 1], pool[rng.index(i)]);
  const std::size_t k = 1 + rng.index(pool.size());
  pool.resize(k);
  return pool;
}

}  // namespace

TEST(VioVariableUpdate, BlockHelpersFollowTheStateLayout) {
  models::Rng rng(1);
  const State s = make_state(rng);
  ASSERT_EQ(s.size(), 15 + 15 + 14 + 5 * 6);
  EXPECT_EQ(imu_variable(s), (StateVariable{0, 15}));
  EXPECT_EQ(imu_pose_variable(s), (StateVariable{0, 6}));
  EXPECT_EQ(imu_velocity_variable(s), (StateVariable{State::kVel, 3}));
  EXPECT_EQ(imu_bias_variable(s), (StateVariable{State::kBg, 6}));
  // camera 0: dt, extrinsics, intrinsics; camera 1: no dt; camera 2: fixed
  EXPECT_EQ(*calib_variable(s, 0), (StateVariable{15, 15}));
  EXPECT_EQ(*time_offset_variable(s, 0), (StateVariable{s.time_offset_index(0), 1}));
  EXPECT_EQ(*extrinsics_variable(s, 0), (StateVariable{s.extrinsics_index(0), 6}));
  EXPECT_EQ(*intrinsics_variable(s, 0), (StateVariable{s.intrinsics_index(0), 8}));
  EXPECT_EQ(*calib_variable(s, 1), (StateVariable{30, 14}));
  EXPECT_FALSE(time_offset_variable(s, 1).has_value());
  EXPECT_FALSE(calib_variable(s, 2).has_value());
  EXPECT_FALSE(extrinsics_variable(s, 2).has_value());
  EXPECT_THROW(calib_variable(s, 3), std::out_of_range);
  EXPECT_THROW(intrinsics_variable(s, -1), std::out_of_range);
  for (int k = 0; k < 5; ++k) EXPECT_EQ(*clone_variable(s, s.clones[k].t_cam), (StateVariable{s.clone_index(k), 6}));
  EXPECT_FALSE(clone_variable(s, 0.123).has_value());
  // all_variables tiles [0, size()) in state order
  const auto all = all_variables(s);
  ASSERT_EQ(all.size(), 1u + 2u + 5u);
  int next = 0;
  for (const auto& v : all) {
    EXPECT_EQ(v.offset, next);
    next = v.end();
  }
  EXPECT_EQ(next, s.size());
  // marginal covariance in the listed order
  const std::vector<StateVariable> vars{*clone_variable(s, s.clones[3].t_cam), imu_velocity_variable(s)};
  const Eigen::MatrixXd Ps = marginal_covariance(s, vars);
  const int c3 = s.clone_index(3);
  EXPECT_EQ(Ps.topLeftCorner(6, 6), s.P.block(c3, c3, 6, 6));
  EXPECT_EQ(Ps.topRightCorner(6, 3), s.P.block(c3, State::kVel, 6, 3));
  EXPECT_EQ(Ps.bottomRightCorner(3, 3), s.P.block(State::kVel, State::kVel, 3, 3));
}

// Random orders (shuffled, non-contiguous subsets), over- and under-determined H, full non-diagonal R.
TEST(VioVariableUpdate, MatchesDenseTextbookUpdate) {
  models::Rng rng(2);
  double worst_P = 0.0, worst_x = 0.0;
  for (int trial = 0; trial < 40; ++trial) {
    const State s0 = make_state(rng);
    std::vector<StateVariable> order = random_order(rng, s0);
    if (trial == 0) {
      // A fixed non-contiguous order against the state order: clone 3, intrinsics of camera 1, IMU pose,
      // clone 0, extrinsics of camera 0.
      order = {*clone_variable(s0, s0.clones[3].t_cam), *intrinsics_variable(s0, 1), imu_pose_variable(s0),
               *clone_variable(s0, s0.clones[0].t_cam), *extrinsics_variable(s0, 0)};
    }
    const int cols = total_size(order);
    const int m = 1 + static_cast<int>(rng.index(static_cast<std::uint64_t>(2 * cols)));
    const Eigen::MatrixXd H = randn(rng, m, cols);
    const Eigen::VectorXd r = 0.1 * randn(rng, m, 1);
    const Eigen::MatrixXd R = random_spd(rng, m, 0.05);

    State s = s0, ref = s0;
    ekf_update(s, order, H, r, R);
    dense_reference_update(ref, full_jacobian(s0, order, H), r, R);
    const Eigen::VectorXd dx_ref = boxminus(ref, s0);
    const double e_P = rel_max(s.P, ref.P);
    const double e_x = boxminus(s, ref).cwiseAbs().maxCoeff() / std::max(1.0, dx_ref.cwiseAbs().maxCoeff());
    EXPECT_LT(e_P, 1e-12) << "trial " << trial << ", m = " << m << ", " << order.size() << " vars";
    EXPECT_LT(e_x, 1e-12) << "trial " << trial;
    EXPECT_GT(dx_ref.norm(), 1e-3);  // the update did move the state (a real comparison)
    worst_P = std::max(worst_P, e_P);
    worst_x = std::max(worst_x, e_x);
  }
  std::printf("worst relative difference to the dense update: P %.2e, x %.2e\n", worst_P, worst_x);
}

// With R = sigma2 I the variable-ordered update is the whole-state ekf_update: all variables in state order and
// shuffled (columns of H permuted alike), and a subset against the full H with zeros outside it.
TEST(VioVariableUpdate, MatchesWholeStateUpdateForIsotropicNoise) {
  models::Rng rng(3);
  const double sigma2 = 0.7;
  for (int trial = 0; trial < 12; ++trial) {
    const State s0 = make_state(rng);
    std::vector<StateVariable> order = all_variables(s0);
    if (trial % 3 == 1) {
      for (std::size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng.index(i)]);
    } else if (trial % 3 == 2) {
      order = random_order(rng, s0);
    }
    const int cols = total_size(order);
    const int m = 1 + static_cast<int>(rng.index(static_cast<std::uint64_t>(s0.size())));
    const Eigen::MatrixXd H = randn(rng, m, cols);
    const Eigen::VectorXd r = 0.1 * randn(rng, m, 1);
    State s_new = s0, s_old = s0;
    ekf_update(s_new, order, H, r, sigma2 * Eigen::MatrixXd::Identity(m, m));
    ekf_update(s_old, full_jacobian(s0, order, H), r, sigma2);
    EXPECT_LT(rel_max(s_new.P, s_old.P), 1e-12) << "trial " << trial;
    EXPECT_LT(boxminus(s_new, s_old).cwiseAbs().maxCoeff(), 1e-12) << "trial " << trial;
  }
}

// Sequential updates keep P exactly symmetric and positive semi-definite, and never increase its diagonal.
TEST(VioVariableUpdate, CovarianceStaysSymmetricPsd) {
  models::Rng rng(4);
  State s = make_state(rng);
  for (int step = 0; step < 30; ++step) {
    const std::vector<StateVariable> order = random_order(rng, s);
    const int cols = total_size(order);
    const int m = 1 + static_cast<int>(rng.index(static_cast<std::uint64_t>(cols)));
    const Eigen::VectorXd diag_before = s.P.diagonal();
    ekf_update(s, order, randn(rng, m, cols), 0.01 * randn(rng, m, 1), random_spd(rng, m, 1e-3));
    ASSERT_TRUE((s.P.array() == s.P.transpose().array()).all()) << "step " << step;
    const Eigen::VectorXd eig = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(s.P).eigenvalues();
    EXPECT_GE(eig.minCoeff(), -1e-12 * eig.maxCoeff()) << "step " << step;
    EXPECT_TRUE((s.P.diagonal().array() <= diag_before.array() * (1.0 + 1e-12)).all()) << "step " << step;
  }
}

TEST(VioVariableUpdate, RejectsBadInputAndLeavesStateUntouched) {
  models::Rng rng(5);
  const State s0 = make_state(rng);
  const std::vector<StateVariable> order{*clone_variable(s0, s0.clones[2].t_cam), imu_velocity_variable(s0)};
  const int m = 4, cols = total_size(order);
  const Eigen::MatrixXd H = randn(rng, m, cols);
  const Eigen::VectorXd r = randn(rng, m, 1);
  const Eigen::MatrixXd R = random_spd(rng, m, 0.1);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    const char* name;
    std::function<void(State&)> call;
  };
  auto with = [&](auto edit) {
    return [&, edit](State& s) {
      std::vector<StateVariable> o = order;
      Eigen::MatrixXd h = H, rr = R;
      Eigen::VectorXd res = r;
      edit(o, h, res, rr);
      ekf_update(s, o, h, res, rr);
    };
  };
  using V = std::vector<StateVariable>;
  using M = Eigen::MatrixXd;
  using X = Eigen::VectorXd;
  const std::vector<Case> cases{
      {"H one column short", with([](V&, M& h, X&, M&) { h = h.leftCols(h.cols() - 1).eval(); })},
      {"H one row short", with([](V&, M& h, X&, M&) { h = h.topRows(h.rows() - 1).eval(); })},
      {"r one row short", with([](V&, M&, X& res, M&) { res = res.head(res.size() - 1).eval(); })},
      {"R wrong size", with([](V&, M&, X&, M& rr) { rr = rr.topLeftCorner(3, 3).eval(); })},
      {"R not square", with([](V&, M&, X&, M& rr) { rr = rr.leftCols(3).eval(); })},
      {"overlapping variables", with([](V& o, M&, X&, M&) { o[1] = {o[0].offset + 4, 3}; })},
      {"same variable twice", with([&](V& o, M& h, X&, M&) {
         o = {order[1], order[1]};
         h = h.leftCols(6).eval();
       })},
      {"negative offset", with([](V& o, M&, X&, M&) { o[1] = {-1, 3}; })},
      {"past the end", with([&](V& o, M&, X&, M&) { o[1] = {s0.size() - 2, 3}; })},
      {"empty variable", with([](V& o, M& h, X&, M&) {
         o[1] = {10, 0};
         h = h.leftCols(6).eval();
       })},
      {"NaN in H", with([&](V&, M& h, X&, M&) { h(1, 2) = nan; })},
      {"Inf in r", with([&](V&, M&, X& res, M&) { res(3) = inf; })},
      {"NaN in R", with([&](V&, M&, X&, M& rr) { rr(0, 0) = nan; })},
      {"R not symmetric", with([](V&, M&, X&, M& rr) { rr(0, 1) += 0.1; })},
      {"R indefinite", with([](V&, M&, X&, M& rr) { rr(2, 2) = -1.0; })},
      {"R singular", with([](V&, M&, X&, M& rr) {
         rr.row(3).setZero();
         rr.col(3).setZero();
       })},
  };
  for (const auto& c : cases) {
    State s = s0;
    try {
      c.call(s);
      ADD_FAILURE() << c.name << ": no exception";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("ekf_update: "), std::string::npos) << c.name << ": " << e.what();
      std::printf("  %-22s -> %s\n", c.name, e.what());
    }
    EXPECT_TRUE(identical(s, s0)) << c.name << ": state changed";
  }
  // Non-finite P: rejected as well (NaN != NaN, so compare with the entry put back).
  State s = s0;
  s.P(3, 3) = nan;
  EXPECT_THROW(ekf_update(s, order, H, r, R), std::invalid_argument);
  EXPECT_TRUE(std::isnan(s.P(3, 3)));
  s.P(3, 3) = s0.P(3, 3);
  EXPECT_TRUE(identical(s, s0));
  // An indefinite P makes S indefinite: std::runtime_error, state untouched.
  State neg = s0;
  neg.P = -s0.P;
  const State neg0 = neg;
  EXPECT_THROW(ekf_update(neg, order, H, r, R), std::runtime_error);
  EXPECT_TRUE(identical(neg, neg0));
  // A valid call still works and moves the state.
  State ok = s0;
  ekf_update(ok, order, H, r, R);
  EXPECT_FALSE(identical(ok, s0));
  // m = 0 is a no-op.
  State none = s0;
  ekf_update(none, order, Eigen::MatrixXd(0, cols), Eigen::VectorXd(0), Eigen::MatrixXd(0, 0));
  EXPECT_TRUE(identical(none, s0));
}
