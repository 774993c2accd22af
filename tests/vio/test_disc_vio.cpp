// DISC-VIO (vio/disc_vio.hpp, vio_sim run_disc_team) against references written here:
//   * (27)-(28) against the textbook EKF of the stacked state [x_i; x_j1; ...] with the CI covariance
//     Diag(P_i/ω_i, P_j1/ω_j1, ...) of (26) on system (25) (explicit inverse), robot i's block of it;
//   * conservativeness: for random true joint covariances with random cross-correlations, the actual error
//     covariance after the update (Joseph form with the code's gain, obtained by probing it with unit residuals)
//     is below the code's P_i+; a plain EKF that ignores the correlations is not, on the same draws;
//   * the split (21) against a Householder QR of H_f (basis-free invariants), and against the MSCKF's (18);
//   * malformed replies rejected with the reason, the state untouched;
//   * a short three-robot team: conservative (ANEES below the 95 % upper bound), common features used, no links =
//     the independent MSCKF, and the same result whatever order the robots are processed in.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <map>
#include <tuple>

#include "coopnav/io/vio_scenario.hpp"
#include "coopnav/models/random.hpp"
#include "coopnav/vio/comm_graph.hpp"
#include "coopnav/vio/disc_vio.hpp"
#include "coopnav/vio/state_helper.hpp"
#include "coopnav/vio_sim/evaluation.hpp"
#include "coopnav/vio_sim/team.hpp"
#include "vio_test_data.hpp"
#include "vio_random.hpp"

using namespace coopnav;
using namespace coopnav::vio;
using vio_test::randn;
using vio_test::rel;
using vio_test::random_spd;

namespace {

double min_eigenvalue(const Eigen::MatrixXd& A) {
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(0.5 * (A + A.transpose())).eigenvalues().minCoeff();
}

/// A random system (25) of robot i (state of n) with L neighbours: H_i over three of robot i's blocks.
struct RandomCi {
  Eigen::MatrixXd P_i;
  CiSystem sys;
};

RandomCi random_ci(models::Rng& rng, int n, const std::vector<int>& neighbour_dims, int rows) {
  RandomCi c;
  c.P_i = random_spd(rng, n, 1.0, 0.05);
  c.sys.vars_i = {{3, 6}, {12, 8}, {n - 6, 6}};
  int cols = 0;
  for (const auto& v : c.sys.vars_i) cols += v.size;
  c.sys.H_i = randn(rng, rows, cols);
  for (int d : neighbour_dims) c.sys.neighbours.push_back({randn(rng, rows, d), random_spd(rng, d, 1.0, 0.05)});
  c.sys.r = randn(rng, rows, 1);
  c.sys.R = 0.5 * Eigen::MatrixXd::Identity(rows, rows);
  return c;
}

/// H_i spread over robot i's whole state (zeros outside its variables).
Eigen::MatrixXd full_columns(const CiSystem& s, int n) {
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(s.r.size(), n);
  int c = 0;
  for (const auto& v : s.vars_i) {
    H.middleCols(v.offset, v.size) = s.H_i.middleCols(c, v.size);
    c += v.size;
  }
  return H;
}

/// The reference: the EKF of the stacked state with covariance Diag(P_i/ω_i, P_j/ω_j, ...) (26) on (25).
void stacked_ekf(const RandomCi& c, const CiWeights& w, Eigen::VectorXd& dx_i, Eigen::MatrixXd& P_i_new) {
  const int n = static_cast<int>(c.P_i.rows());
  int N = n;
  for (const auto& t : c.sys.neighbours) N += static_cast<int>(t.P.rows());
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(N, N), H(c.sys.r.size(), N);
  P.topLeftCorner(n, n) = c.P_i / w.omega_i;
  H.leftCols(n) = full_columns(c.sys, n);
  int o = n;
  for (std::size_t l = 0; l < c.sys.neighbours.size(); ++l) {
    const auto& t = c.sys.neighbours[l];
    const int d = static_cast<int>(t.P.rows());
    P.block(o, o, d, d) = t.P / w.omega_j[l];
    H.middleCols(o, d) = t.H;
    o += d;
  }
  const Eigen::MatrixXd K = P * H.transpose() * (H * P * H.transpose() + c.sys.R).inverse();
  const Eigen::MatrixXd P_new = P - K * H * P;
  dx_i = (K * c.sys.r).head(n);
  P_i_new = P_new.topLeftCorner(n, n);
}

/// A state with one camera (everything estimated), `clones` clones at t = 0.1 k and a random SPD covariance.
State random_state(models::Rng& rng, int clones) {
  ImuState imu;
  imu.q_I_G = rot_to_jpl(exp_so3(Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal())));
  imu.p_G_I = randn(rng, 3, 1);
  State s(1.0, imu, {CameraCalib{}}, {CameraOptions{}});
  for (int k = 0; k < clones; ++k) {
    Clone c;
    c.t_cam = 0.1 * k;
    c.q_I_G = c.q_I_G_fej = rot_to_jpl(exp_so3(0.1 * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal())));
    c.p_G_I = c.p_G_I_fej = 0.2 * k * Eigen::Vector3d::UnitX();
    s.clones.push_back(c);
  }
  s.P = random_spd(rng, s.size(), 1e-3, 0.05);
  return s;
}

}  // namespace

TEST(DiscVio, CiUpdateEqualsTheEkfOfTheStackedStateWithTheCiCovariance) {
  models::Rng rng(20210530);
  double worst = 0.0;
  for (int trial = 0; trial < 6; ++trial) {
    const RandomCi c = random_ci(rng, 40, trial % 2 ? std::vector<int>{20, 26} : std::vector<int>{18}, 3 + 3 * (trial % 3));
    const int L = static_cast<int>(c.sys.neighbours.size());
    CiOptions trace_optimal;
    trace_optimal.weighting = CiWeighting::kTraceOptimal;
    CiWeights arbitrary;
    arbitrary.omega_i = 0.5;
    arbitrary.omega_j.assign(static_cast<std::size_t>(L), 0.5 / L);
    for (const CiWeights& w : {fixed_ci_weights(L, 0.008), trace_optimal_ci_weights(c.P_i, c.sys, trace_optimal), arbitrary}) {
      const CiUpdate u = ci_update(c.P_i, c.sys, w);
      Eigen::VectorXd dx;
      Eigen::MatrixXd P_new;
      stacked_ekf(c, w, dx, P_new);
      worst = std::max({worst, rel(u.dx_i, dx), rel(u.P_i, P_new)});
      EXPECT_LT(rel(u.dx_i, dx), 1e-10) << "(27), trial " << trial << ", omega_i " << w.omega_i;
      EXPECT_LT(rel(u.P_i, P_new), 1e-10) << "(28), trial " << trial << ", omega_i " << w.omega_i;
    }
  }
  // The paper's example: two neighbours at 0.008 leave robot i 0.984.
  EXPECT_DOUBLE_EQ(fixed_ci_weights(2, 0.008).omega_i, 0.984);
  std::printf("largest relative difference to the stacked EKF: %.2e\n", worst);
}

TEST(DiscVio, CiUpdateIsConservativeForAnyCrossCorrelationAndTheTraceOptimalWeightsBeatTheFixedOnes) {
  models::Rng rng(777);
  int naive_overconfident = 0, trials = 0;
  double worst_margin = std::numeric_limits<double>::infinity();
  for (int trial = 0; trial < 12; ++trial) {
    const int n = 30;
    const std::vector<int> d = trial % 2 ? std::vector<int>{14, 20} : std::vector<int>{16};
    const int rows = 3 * static_cast<int>(d.size());
    int N = n;
    for (int x : d) N += x;
    // True joint covariance with random cross-correlations (strongly mixed factors).
    const Eigen::MatrixXd B = randn(rng, N, N);
    Eigen::MatrixXd P_true = B * B.transpose() / N;
    P_true.diagonal().array() += 0.02;
    RandomCi c = random_ci(rng, n, d, rows);
    c.P_i = P_true.topLeftCorner(n, n);
    for (std::size_t l = 0, o = n; l < d.size(); o += d[l], ++l) c.sys.neighbours[l].P = P_true.block(o, o, d[l], d[l]);
    Eigen::MatrixXd H(rows, N);  // the joint Jacobian of (25)
    H.leftCols(n) = full_columns(c.sys, n);
    for (std::size_t l = 0, o = n; l < d.size(); o += d[l], ++l) H.middleCols(o, d[l]) = c.sys.neighbours[l].H;
    // Actual covariance of robot i's error after a correction dx_i = K r: e+ = [I 0] e - K (H e + n).
    const auto actual = [&](const Eigen::MatrixXd& K) {
      Eigen::MatrixXd A = -K * H;
      A.leftCols(n) += Eigen::MatrixXd::Identity(n, n);
      return Eigen::MatrixXd(A * P_true * A.transpose() + K * c.sys.R * K.transpose());  // Joseph form
    };
    CiOptions opt;
    opt.weighting = CiWeighting::kTraceOptimal;
    const std::vector<CiWeights> weights{fixed_ci_weights(static_cast<int>(d.size()), 0.008),
                                         trace_optimal_ci_weights(c.P_i, c.sys, opt)};
    std::vector<double> trace;
    for (const CiWeights& w : weights) {
      const CiUpdate u = ci_update(c.P_i, c.sys, w);
      Eigen::MatrixXd K(n, rows);  // the code's gain, probed column by column (27) is linear in r'
      for (int k = 0; k < rows; ++k) {
        CiSystem probe = c.sys;
        probe.r = Eigen::VectorXd::Unit(rows, k);
        K.col(k) = ci_update(c.P_i, probe, w).dx_i;
      }
      const double margin = min_eigenvalue(u.P_i - actual(K)) / u.P_i.norm();
      worst_margin = std::min(worst_margin, margin);
      EXPECT_GT(margin, -1e-12) << "P_i+ below the actual error covariance, trial " << trial << ", omega_i " << w.omega_i;
      trace.push_back(u.P_i.trace());
    }
    EXPECT_LE(trace[1], trace[0] * (1.0 + 1e-12)) << "trial " << trial << ": trace-optimal above the fixed weights";
    EXPECT_NEAR(trace[1], ci_posterior_trace(c.P_i, c.sys, weights[1].omega_i), 1e-9 * trace[1]);
    // The plain EKF with Diag(P_i, P_j) (correlations ignored, no CI): its claimed P_i+ against its actual one.
    Eigen::MatrixXd P_naive = Eigen::MatrixXd::Zero(N, N);
    P_naive.topLeftCorner(n, n) = c.P_i;
    for (std::size_t l = 0, o = n; l < d.size(); o += d[l], ++l) P_naive.block(o, o, d[l], d[l]) = c.sys.neighbours[l].P;
    const Eigen::MatrixXd K_all = P_naive * H.transpose() * (H * P_naive * H.transpose() + c.sys.R).inverse();
    const Eigen::MatrixXd claimed = (P_naive - K_all * H * P_naive).topLeftCorner(n, n);
    naive_overconfident += min_eigenvalue(claimed - actual(K_all.topRows(n))) < -1e-9 ? 1 : 0;
    ++trials;
  }
  std::printf("smallest eigenvalue of P_i+ - actual (relative): %.2e; plain EKF overconfident in %d of %d draws\n",
              worst_margin, naive_overconfident, trials);
  EXPECT_GT(naive_overconfident, trials / 2) << "the draws must have cross-correlations that matter";
}

TEST(DiscVio, SplitZeroesTheFeatureJacobianBelowRowThreeWithAnOrthogonalRotation) {
  models::Rng rng(4242);
  for (int m : {1, 2, 5, 12}) {
    const int rows = 2 * m, n = 45;
    const Eigen::MatrixXd H_f = randn(rng, rows, 3), H_x = randn(rng, rows, n);
    const Eigen::VectorXd r = randn(rng, rows, 1);
    const FeatureSplit s = split_feature_system(H_f, H_x, r);
    const int t = std::min(3, rows);
    ASSERT_EQ(s.r_top.size(), t);
    ASSERT_EQ(s.r_bottom.size(), rows - t);
    ASSERT_EQ(s.H_x_bottom.rows(), rows - t);
    if (rows > 3) {
      EXPECT_LT(s.H_f_bottom.cwiseAbs().maxCoeff(), 1e-13 * H_f.norm()) << "H_2,f of (21)";
    }
    for (int a = 0; a < t; ++a)
      for (int b = 0; b < std::min(a, 3); ++b) EXPECT_LT(std::abs(s.H_f_top(a, b)), 1e-13 * H_f.norm()) << "H_1,f upper triangular";
    // The rotation is orthogonal: the norm of r and the Gram matrix of [H_x H_f r] are preserved.
    Eigen::MatrixXd before(rows, n + 4), after(rows, n + 4);
    before << H_x, H_f, r;
    after.topRows(t) << s.H_x_top, s.H_f_top, s.r_top;
    if (rows > t) after.bottomRows(rows - t) << s.H_x_bottom, s.H_f_bottom, s.r_bottom;
    EXPECT_NEAR(after.col(n + 3).norm(), r.norm(), 1e-12 * r.norm());
    EXPECT_LT(rel(after.transpose() * after, before.transpose() * before), 1e-13);
    // Against a Householder QR of H_f: N = the last rows - 3 columns of Q span its left nullspace; the bottom of
    // (21) is N^T applied to (H_x, r) up to an orthogonal change of basis: compare the basis-free products.
    if (rows > 3) {
      const Eigen::HouseholderQR<Eigen::MatrixXd> qr(H_f);
      const Eigen::MatrixXd Q = qr.householderQ() * Eigen::MatrixXd::Identity(rows, rows);
      const Eigen::MatrixXd N = Q.rightCols(rows - 3);
      const Eigen::MatrixXd NHx = N.transpose() * H_x;
      const Eigen::VectorXd Nr = N.transpose() * r;
      EXPECT_LT(rel(s.H_x_bottom.transpose() * s.H_x_bottom, NHx.transpose() * NHx), 1e-12);
      EXPECT_LT(rel(s.H_x_bottom.transpose() * s.r_bottom, NHx.transpose() * Nr), 1e-12);
      EXPECT_NEAR(s.r_bottom.norm(), Nr.norm(), 1e-12 * r.norm());
      const Eigen::MatrixXd R = qr.matrixQR().topRows(3).triangularView<Eigen::Upper>();
      for (int a = 0; a < 3; ++a) EXPECT_NEAR(std::abs(s.H_f_top(a, a)), std::abs(R(a, a)), 1e-12 * H_f.norm());
      // The bottom is the MSCKF's (18) of the same system: the same rotations, the same numbers.
      Eigen::MatrixXd H_f2 = H_f, H_x2 = H_x;
      Eigen::VectorXd r2 = r;
      nullspace_project_givens(H_f2, H_x2, r2);
      EXPECT_EQ(H_x2, s.H_x_bottom);
      EXPECT_EQ(r2, s.r_bottom);
    }
  }
  EXPECT_THROW(split_feature_system(Eigen::MatrixXd::Zero(4, 2), Eigen::MatrixXd::Zero(4, 5), Eigen::VectorXd::Zero(4)),
               std::invalid_argument);
}

TEST(DiscVio, NeighbourTopIsTheGivensTopUpToAnOrthogonalChangeOfBasis) {
  // feature_top (Householder) against split_feature_system (Givens): the tops span the same rows, so their Gram
  // matrices over [H_x H_f r] agree (equal iff the two are related by an orthogonal t x t transform).
  models::Rng rng(777);
  for (int m : {1, 2, 5, 12}) {
    const int rows = 2 * m, n = 40;
    const Eigen::MatrixXd H_f = randn(rng, rows, 3), H_x = randn(rng, rows, n);
    const Eigen::VectorXd r = randn(rng, rows, 1);
    const FeatureSplit s = split_feature_system(H_f, H_x, r);
    const TopSystem top = feature_top(H_f, H_x, r);
    const int t = std::min(3, rows);
    ASSERT_EQ(top.r.size(), t);
    ASSERT_EQ(top.H_x.rows(), t);
    ASSERT_EQ(top.H_f.rows(), t);
    Eigen::MatrixXd givens(t, n + 4), householder(t, n + 4);
    givens << s.H_x_top, s.H_f_top, s.r_top;
    householder << top.H_x, top.H_f, top.r;
    EXPECT_LT(rel(householder.transpose() * householder, givens.transpose() * givens), 1e-12) << rows << " rows";
    for (int a = 0; a < t; ++a)
      for (int b = 0; b < a; ++b) EXPECT_EQ(top.H_f(a, b), 0.0) << "H_1,f upper triangular";
  }
  EXPECT_THROW(feature_top(Eigen::MatrixXd::Zero(4, 3), Eigen::MatrixXd::Zero(5, 2), Eigen::VectorXd::Zero(4)),
               std::invalid_argument);
}

TEST(DiscVio, StackedTopsAreProjectedOntoTheLeftNullspaceOfTheStackedFeatureJacobian) {
  models::Rng rng(99);
  std::vector<TopSystem> tops;
  const std::vector<std::pair<int, int>> shape{{3, 20}, {3, 14}, {2, 8}};  // (rows, columns) of each robot's top
  int rows = 0, cols = 0;
  for (auto [t, c] : shape) {
    tops.push_back({randn(rng, t, 1), randn(rng, t, c), randn(rng, t, 3)});
    rows += t;
    cols += c;
  }
  const ProjectedCommonSystem p = stack_and_project(tops);
  ASSERT_EQ(p.r.size(), rows - 3);
  ASSERT_EQ(p.H.size(), 3u);
  Eigen::MatrixXd Hx = Eigen::MatrixXd::Zero(rows, cols), Hf(rows, 3), Hp(rows - 3, cols);
  Eigen::VectorXd r(rows);
  for (int o = 0, row = 0, col = 0; o < 3; row += shape[o].first, col += shape[o].second, ++o) {
    Hx.block(row, col, shape[o].first, shape[o].second) = tops[o].H_x;
    Hf.middleRows(row, shape[o].first) = tops[o].H_f;
    r.segment(row, shape[o].first) = tops[o].r;
    Hp.middleCols(col, shape[o].second) = p.H[o];
  }
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(Hf);
  const Eigen::MatrixXd N = (qr.householderQ() * Eigen::MatrixXd::Identity(rows, rows)).rightCols(rows - 3);
  EXPECT_LT(rel(Hp.transpose() * Hp, (N.transpose() * Hx).transpose() * (N.transpose() * Hx)), 1e-12);
  EXPECT_LT(rel(Hp.transpose() * p.r, (N.transpose() * Hx).transpose() * (N.transpose() * r)), 1e-12);
  // Three rows in all: no constraint is left.
  EXPECT_EQ(stack_and_project({tops[0]}).r.size(), 0);
}

TEST(DiscVio, BadRepliesAreRejectedWithTheReasonAndTheStateUntouched) {
  models::Rng rng(5);
  const State j_state = random_state(rng, 6);
  State i_state = random_state(rng, 6);
  std::map<std::uint64_t, FeatureTrack> seen;
  seen[17].id = 17;
  for (int k = 1; k < 5; ++k) seen[17].obs.push_back({0.1 * k, 0, Eigen::Vector2d(300 + k, 200 - k)});
  const std::vector<int> team{1, 2, 3};
  // A good reply: the clones at the requested stamps only, and the calibration's and those clones' covariance.
  const auto good = make_neighbour_reply(2, j_state, seen, {{17, {0.2, 0.3, 0.9}}});
  ASSERT_TRUE(good);
  ASSERT_EQ(good->clones.size(), 2u);
  ASSERT_EQ(good->tracks.size(), 1u);
  ASSERT_EQ(good->tracks[0].obs.size(), 2u);
  EXPECT_EQ(good->P.rows(), 14 + 12);
  EXPECT_EQ(good->P.block(14, 14, 6, 6), j_state.P.block(j_state.clone_index(2), j_state.clone_index(2), 6, 6));
  EXPECT_EQ(good->P.block(0, 20, 14, 6), j_state.P.block(j_state.extrinsics_index(0), j_state.clone_index(3), 14, 6));
  EXPECT_GT(reply_wire_bytes(*good), static_cast<std::size_t>(8 * 26 * 26));
  EXPECT_NO_THROW(validate_reply(*good, {17}, 1, team));
  int left_out = 0;
  EXPECT_FALSE(make_neighbour_reply(2, j_state, seen, {{17, {5.0}}, {18, {0.2}}}, &left_out));  // no clone held
  EXPECT_EQ(left_out, 2);

  const std::vector<std::pair<std::string, std::function<void(NeighbourReply&)>>> bad{
      {"is not in the team", [](NeighbourReply& r) { r.robot = 9; }},
      {"does not answer itself", [](NeighbourReply& r) { r.robot = 1; }},
      {"feature 18: robot 1 did not ask about it", [](NeighbourReply& r) { r.tracks[0].id = 18; }},
      {"feature 17: two tracks", [](NeighbourReply& r) { r.tracks.push_back(r.tracks[0]); }},
      {"expected 26x26", [](NeighbourReply& r) { r.P = Eigen::MatrixXd::Identity(20, 20); }},
      {"non-finite entry", [](NeighbourReply& r) { r.P(3, 4) = r.P(4, 3) = std::numeric_limits<double>::quiet_NaN(); }},
      {"not symmetric", [](NeighbourReply& r) { r.P(0, 5) += 1.0; }},
      {"negative variance", [](NeighbourReply& r) { r.P(2, 2) = -1e-3; }},
      {"not positive semi-definite", [](NeighbourReply& r) { r.P(0, 1) = r.P(1, 0) = 10.0 * std::sqrt(r.P(0, 0) * r.P(1, 1)); }},
      {"non-finite value", [](NeighbourReply& r) { r.clones[1].p_G_I.x() = std::numeric_limits<double>::infinity(); }},
      {"no clone in the reply (a clone robot 2 no longer holds)", [](NeighbourReply& r) {
         r.clones.pop_back();
         r.P = r.P.topLeftCorner(20, 20).eval();
       }},
      {"feature 17: an observation of unknown camera 2", [](NeighbourReply& r) { r.tracks[0].obs[0].cam = 2; }},
      {"not strictly increasing", [](NeighbourReply& r) { std::swap(r.clones[0], r.clones[1]); }},
      {"feature 17: no observation", [](NeighbourReply& r) { r.tracks[0].obs.clear(); }},
      {"cameras and", [](NeighbourReply& r) { r.cam_options.push_back(CameraOptions{}); }},
  };
  const DiscUpdater updater(1, team, DiscOptions{});
  const FeatureTrack own = seen[17];
  NeighbourReply from_3 = *good;
  from_3.robot = 3;
  for (const auto& [reason, corrupt] : bad) {
    NeighbourReply r = *good;
    corrupt(r);
    try {
      validate_reply(r, {17}, 1, team);
      ADD_FAILURE() << "accepted a reply that should fail with '" << reason << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(reason), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("to robot 1"), std::string::npos) << e.what();
    }
    const State before = i_state;
    EXPECT_THROW(updater.update(i_state, {}, {own}, {from_3, r}), std::invalid_argument) << reason;
    EXPECT_EQ(i_state.P, before.P) << reason;
    EXPECT_EQ(i_state.imu.p_G_I, before.imu.p_G_I) << reason;
    EXPECT_EQ(i_state.clones.size(), before.clones.size()) << reason;
  }
  // Two replies of one robot at one image.
  EXPECT_THROW(updater.update(i_state, {}, {own}, {*good, *good}), std::invalid_argument);
  // Weights that do not sum to one.
  const RandomCi c = random_ci(rng, 30, {12}, 3);
  EXPECT_THROW(ci_update(c.P_i, c.sys, CiWeights{0.9, {0.2}}), std::invalid_argument);
  EXPECT_THROW(fixed_ci_weights(200, 0.008), std::invalid_argument);
}

namespace {

/// Two robots near each other, 8 clones each along a line, one camera (identity extrinsics) looking along +z of G,
/// and `features` points 4-8 m ahead that both see in every clone (pixels from the true poses + 1 px noise); the
/// estimates are the truth perturbed by the covariance's scale.
struct Scene {
  State i, j;
  std::vector<FeatureTrack> tracks_i;
  std::map<std::uint64_t, FeatureTrack> seen_j;
};

Scene make_scene(models::Rng& rng, int features) {
  const auto robot = [&](const Eigen::Vector3d& start, std::vector<Clone>& truth) {
    ImuState imu;
    State s(1.0, imu, {CameraCalib{}}, {CameraOptions{}});
    s.cams[0].q_C_I = JplQuat(0, 0, 0, 1);
    s.cams[0].p_C_I.setZero();
    for (int k = 0; k < 8; ++k) {
      Clone c;
      c.t_cam = 0.1 * k;
      c.q_I_G = rot_to_jpl(exp_so3(0.02 * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal())));
      c.p_G_I = start + Eigen::Vector3d(0.15 * k, 0.02 * rng.normal(), 0.0);
      truth.push_back(c);
      Clone e = c;  // the estimate: 1 mrad and 5 mm off
      e.q_I_G = e.q_I_G_fej = jpl_retract(c.q_I_G, 1e-3 * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()));
      e.p_G_I = e.p_G_I_fej = c.p_G_I + 5e-3 * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
      s.clones.push_back(e);
    }
    Eigen::MatrixXd P = random_spd(rng, s.size(), 1e-6, 0.05);
    P.block(s.intrinsics_index(0), s.intrinsics_index(0), 8, 8).diagonal().array() += 0.5;  // px²
    s.P = P;
    return s;
  };
  Scene sc{State(1.0, ImuState{}, {CameraCalib{}}, {CameraOptions{}}), State(1.0, ImuState{}, {CameraCalib{}}, {CameraOptions{}}), {}, {}};
  std::vector<Clone> ti, tj;
  sc.i = robot(Eigen::Vector3d::Zero(), ti);
  sc.j = robot(Eigen::Vector3d(0.5, -0.4, 0.1), tj);
  for (int f = 0; f < features; ++f) {
    const Eigen::Vector3d p(rng.uniform(-1.5, 1.5), rng.uniform(-1.0, 1.0), rng.uniform(4.0, 8.0));
    FeatureTrack a, b;
    a.id = b.id = 100 + f;
    for (int k = 0; k < 8; ++k) {
      for (auto [truth, track, state] : {std::tuple{&ti, &a, &sc.i}, std::tuple{&tj, &b, &sc.j}}) {
        const auto& cal = state->cams[0];
        const Eigen::Vector2d z = project((*truth)[k].q_I_G, (*truth)[k].p_G_I, cal.q_C_I, cal.p_C_I, cal.model, cal.zeta, p);
        track->obs.push_back({0.1 * k, 0, z + Eigen::Vector2d(rng.normal(), rng.normal())});
      }
    }
    sc.tracks_i.push_back(a);
    sc.seen_j[b.id] = b;
  }
  return sc;
}

}  // namespace

TEST(DiscVio, OneCommonFeatureGivesTheSameUpdatePerFeatureAndPerImageAndUsesItsBottomAsAnMsckfRow) {
  models::Rng rng(31);
  const Scene sc = make_scene(rng, 1);
  std::vector<FeatureRequest> ask{{100, {0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7}}};
  const auto reply = make_neighbour_reply(2, sc.j, sc.seen_j, ask);
  ASSERT_TRUE(reply);
  DiscOptions per_feature, per_image;
  per_feature.schedule = CiSchedule::kPerFeature;
  per_image.schedule = CiSchedule::kPerImage;
  State a = sc.i, b = sc.i;
  const DiscStats sa = DiscUpdater(1, {1, 2}, per_feature).update(a, {}, sc.tracks_i, {*reply});
  const DiscStats sb = DiscUpdater(1, {1, 2}, per_image).update(b, {}, sc.tracks_i, {*reply});
  ASSERT_EQ(sa.common_used, 1);
  ASSERT_EQ(sb.common_used, 1);
  EXPECT_EQ(sa.bottom_used, 1);
  EXPECT_EQ(sa.ekf_rows, 2 * 8 - 3);  // the bottom of (21)
  EXPECT_EQ(sa.ci_rows, 3 + 3 - 3);   // (25): two tops of 3 rows, minus 3
  EXPECT_NEAR(sa.omega_i_sum, 0.992, 1e-15);
  EXPECT_LT(rel(a.P, b.P), 1e-10);
  EXPECT_LT((a.clones[3].p_G_I - b.clones[3].p_G_I).norm(), 1e-12);
  EXPECT_LT((a.imu.p_G_I - b.imu.p_G_I).norm(), 1e-12);
  // The state moved and its covariance is symmetric and positive definite.
  EXPECT_GT((a.clones[3].p_G_I - sc.i.clones[3].p_G_I).norm(), 1e-6);
  EXPECT_GT(min_eigenvalue(a.P), 0.0);
  // Without the reply it is robot i's independent MSCKF feature: 2m - 3 rows, no CI.
  State c = sc.i;
  const DiscStats sc_ = DiscUpdater(1, {1, 2}, per_feature).update(c, {}, sc.tracks_i, {});
  EXPECT_EQ(sc_.independent.features_used, 1);
  EXPECT_EQ(sc_.ci_updates, 0);
}

TEST(DiscVio, ManyCommonFeaturesOfAnImageAreOneCiUpdatePerImageAndOneReplyCarriesEveryCloneOnce) {
  models::Rng rng(32);
  const Scene sc = make_scene(rng, 12);
  std::vector<FeatureRequest> ask;
  for (const auto& t : sc.tracks_i) ask.push_back({t.id, {0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7}});
  const auto reply = make_neighbour_reply(2, sc.j, sc.seen_j, ask);
  ASSERT_TRUE(reply);
  EXPECT_EQ(reply->clones.size(), 8u);  // every clone travels once for the 12 features
  DiscOptions per_feature, per_image;
  per_feature.schedule = CiSchedule::kPerFeature;
  per_image.schedule = CiSchedule::kPerImage;
  State a = sc.i, b = sc.i;
  const DiscStats sa = DiscUpdater(1, {1, 2}, per_feature).update(a, {}, sc.tracks_i, {*reply});
  const DiscStats sb = DiscUpdater(1, {1, 2}, per_image).update(b, {}, sc.tracks_i, {*reply});
  EXPECT_EQ(sa.ci_updates, 12);
  EXPECT_EQ(sb.ci_updates, 1);
  EXPECT_EQ(sb.common_used, 12);
  // Per image the covariance is scaled by 1/ω_i once, per feature twelve times: the per-image posterior is tighter.
  EXPECT_LT(b.P.trace(), a.P.trace());
  EXPECT_GT(min_eigenvalue(b.P), 0.0);
}

// ---------------------------------------------------------------------------------------------------------------
// Team runs (vio_udel_gore, shortened).

namespace {

io::VioScenario gore(double duration) {
  auto s = io::load_vio_scenario(std::string(COOPNAV_SOURCE_DIR) + "/configs/scenarios/vio_udel_gore.yaml");
  s.duration = duration;
  return s;
}

}  // namespace

TEST(DiscVioTeam, ThreeRobotsAreConservativeAndUseCommonFeaturesWithEitherSchedule) {
  REQUIRE_DATA(vio_test::traj("udel_gore"));
  const auto s = gore(5.0);
  for (const auto schedule : {CiSchedule::kPerFeature, CiSchedule::kPerImage}) {
    vio_sim::DiscTeamOptions options;
    options.schedule = schedule;
    vio_sim::VioMonteCarlo disc(s.rpe_segments), ind(s.rpe_segments);
    std::map<int, vio::DiscStats> totals;
    for (int run = 0; run < 3; ++run) {
      const auto team = vio_sim::make_team(s, static_cast<std::uint64_t>(run));
      ASSERT_EQ(team.members.size(), 3u);
      std::vector<vio_sim::DiscRobotStats> st;
      const auto d = vio_sim::run_disc_team(team, options, &st);
      const auto a = vio_sim::run_team(team);
      for (std::size_t i = 0; i < team.members.size(); ++i) {
        disc.add(team.members[i].id, d[i], 0.0);
        ind.add(team.members[i].id, a[i], 0.0);
        vio_sim::add_disc_stats(totals[st[i].id], st[i].totals);
        EXPECT_EQ(st[i].skipped_out_of_range, 0);
        EXPECT_GT(st[i].replies_sent, 0);
      }
    }
    const char* name = schedule == CiSchedule::kPerFeature ? "per feature" : "per image";
    double pos_disc = 0.0, pos_ind = 0.0;
    for (int id : disc.robots()) {
      pos_disc += disc.summary(id)["pos_rmse_m"].get<double>();
      pos_ind += ind.summary(id)["pos_rmse_m"].get<double>();
    }
    // One CI update per image (the default) already helps in 5 s (the paper's schedule needs longer to show it, or
    // never does: docs/disc_vio.md).
    if (schedule == CiSchedule::kPerImage) {
      EXPECT_LT(pos_disc, pos_ind) << "the team's position RMSE, DISC-VIO vs independent";
    }
    for (int id : disc.robots()) {
      const auto j = disc.summary(id), a = ind.summary(id);
      const double upper = j["anees_bounds"][1];
      const auto& t = totals[id];
      std::printf("%s, robot %d: DISC-VIO %.3f deg / %.3f m, ANEES %.2f / %.2f (upper %.2f); independent %.3f / %.3f, "
                  "ANEES %.2f / %.2f; %d common features in, %d used in %d CI updates, %d gated, %.0f bytes/reply\n",
                  name, id, j["ori_rmse_deg"].get<double>(), j["pos_rmse_m"].get<double>(), j["anees_ori"].get<double>(),
                  j["anees_pos"].get<double>(), upper, a["ori_rmse_deg"].get<double>(), a["pos_rmse_m"].get<double>(),
                  a["anees_ori"].get<double>(), a["anees_pos"].get<double>(), t.common_in, t.common_used, t.ci_updates,
                  t.common_rejected_chi2, static_cast<double>(t.reply_bytes) / std::max(1, t.replies));
      EXPECT_LT(j["anees_ori"].get<double>(), upper) << name << ", robot " << id;
      EXPECT_LT(j["anees_pos"].get<double>(), upper) << name << ", robot " << id;
      EXPECT_GT(t.common_used, 0) << name << ", robot " << id;
      EXPECT_GT(t.neighbour_terms, t.ci_updates) << name << ", robot " << id << ": CI updates with two neighbours too";
      // Fixed weights (Sec. V): Σ ω_i = Σ (1 − 0.008 L).
      EXPECT_NEAR(t.omega_i_sum, t.ci_updates - 0.008 * t.neighbour_terms, 1e-9 * t.ci_updates);
    }
  }
}

// The one link decision of run_disc_team and the nodes (vio/comm_graph.hpp).
TEST(CommLinks, RingRangeAllAndNoneAndTheirErrors) {
  using vio::CommGraph;
  const std::vector<int> five = {7, 2, 9, 4, 5};  // ring order by id: 2 4 5 7 9
  const vio::CommLinks ring({CommGraph::kRing, 5.0}, five);
  EXPECT_TRUE(ring.linked(1, 2, 4));
  EXPECT_TRUE(ring.linked(1, 4, 2));
  EXPECT_TRUE(ring.linked(1, 9, 2));  // cyclic
  EXPECT_FALSE(ring.linked(1, 2, 5));
  EXPECT_FALSE(ring.linked(1, 4, 7));
  EXPECT_FALSE(ring.linked(1, 4, 4));
  const vio::CommLinks ring3({CommGraph::kRing, 5.0}, {1, 2, 3});
  EXPECT_TRUE(ring3.linked(1, 1, 3) && ring3.linked(1, 1, 2) && ring3.linked(1, 2, 3));  // three: all-to-all
  const vio::CommLinks all({CommGraph::kAllToAll, 5.0}, five), none({CommGraph::kNone, 5.0}, five);
  EXPECT_TRUE(all.linked(3, 2, 9));
  EXPECT_FALSE(all.linked(3, 9, 9));
  EXPECT_FALSE(none.linked(3, 2, 9));
  // Range: at most range_m apart at that step's image; after its last image a robot stays where it was.
  const vio::CommLinks range({CommGraph::kRange, 2.0}, {1, 2},
                             {{1, {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 0, 0)}},
                              {2, {Eigen::Vector3d(2, 0, 0), Eigen::Vector3d(0, 2.5, 0)}}});
  EXPECT_TRUE(range.linked(1, 1, 2));  // exactly 2 m
  EXPECT_FALSE(range.linked(2, 2, 1));
  EXPECT_FALSE(range.linked(3, 1, 2));  // robot 2 has left at 2.5 m
  // A robot outside the team (a message of an unknown sender) has no link and throws nothing.
  EXPECT_FALSE(range.linked(1, 1, 3));
  EXPECT_FALSE(all.linked(1, 2, 3));
  EXPECT_FALSE(ring.linked(1, 2, 3));
  for (const auto& name : {"all", "ring", "range", "none"}) EXPECT_EQ(vio::to_string(vio::comm_graph_from_string(name)), name);
  const auto message = [](const std::function<void()>& f) {
    try {
      f();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([] { vio::comm_graph_from_string("star"); }).find("graph: expected 'all', 'ring', 'range' or 'none', got 'star'"),
            std::string::npos);
  for (const double r : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    EXPECT_NE(message([&] { vio::CommLinks({CommGraph::kRange, r}, {1, 2}, {{1, {Eigen::Vector3d::Zero()}}, {2, {Eigen::Vector3d::Zero()}}}); })
                  .find("range_m: the radius of graph 'range' must be a finite number of metres > 0"),
              std::string::npos) << r;
  }
  EXPECT_NO_THROW(vio::validate({CommGraph::kRing, -1.0}));  // the radius of another graph is not used
  EXPECT_NE(message([] { vio::CommLinks({CommGraph::kRange, 2.0}, {1, 2}, {{1, {Eigen::Vector3d::Zero()}}}); })
                .find("no true positions of robot 2"),
            std::string::npos);
}

TEST(DiscVioTeam, WithoutLinksEveryRobotIsTheIndependentMsckf) {
  REQUIRE_DATA(vio_test::traj("udel_gore"));
  auto team = vio_sim::make_team(gore(3.0), 1);
  team.comm.graph = vio_sim::CommGraph::kNone;
  std::vector<vio_sim::DiscRobotStats> st;
  const auto d = vio_sim::run_disc_team(team, {}, &st);
  const auto a = vio_sim::run_team(team);
  ASSERT_EQ(d.size(), a.size());
  for (std::size_t i = 0; i < d.size(); ++i) {
    ASSERT_EQ(d[i].records.size(), a[i].records.size());
    EXPECT_GT(d[i].features_used, 100);
    EXPECT_EQ(st[i].totals.common_in, 0);
    for (std::size_t k = 0; k < d[i].records.size(); ++k) {
      ASSERT_EQ(d[i].records[k].frame, a[i].records[k].frame);
      ASSERT_EQ(d[i].records[k].features_used, a[i].records[k].features_used) << "frame " << k;
      ASSERT_NEAR(d[i].records[k].pos_err_m, a[i].records[k].pos_err_m, 1e-12) << "frame " << k;
      ASSERT_NEAR(d[i].records[k].nees_ori, a[i].records[k].nees_ori, 1e-9 * (1 + a[i].records[k].nees_ori)) << "frame " << k;
    }
    EXPECT_LT(rel(d[i].final_state.P, a[i].final_state.P), 1e-12);
  }
}

TEST(DiscVioTeam, TheResultDoesNotDependOnTheOrderTheRobotsAreProcessedIn) {
  REQUIRE_DATA(vio_test::traj("udel_gore"));
  auto team = vio_sim::make_team(gore(3.0), 2);
  team.comm = {vio_sim::CommGraph::kRange, 1.6};  // a range graph, links coming and going, exercises the skips too
  vio_sim::VioTeam reversed = team;
  std::reverse(reversed.sims.begin(), reversed.sims.end());
  std::reverse(reversed.members.begin(), reversed.members.end());
  vio_sim::DiscTeamOptions range;
  range.schedule = CiSchedule::kPerImage;
  std::vector<vio_sim::DiscRobotStats> st;
  const auto a = vio_sim::run_disc_team(team, range, &st);
  const auto b = vio_sim::run_disc_team(reversed, range);
  const std::size_t N = team.members.size();
  long used = 0, links = 0, frames = 0;
  for (std::size_t i = 0; i < N; ++i) {
    const auto& x = a[i];
    const auto& y = b[N - 1 - i];
    ASSERT_EQ(x.records.size(), y.records.size());
    for (std::size_t k = 0; k < x.records.size(); ++k) {
      ASSERT_EQ(x.records[k].p_est, y.records[k].p_est) << "robot " << team.members[i].id << " frame " << k;
      ASSERT_EQ(x.records[k].q_est.coeffs(), y.records[k].q_est.coeffs());
    }
    EXPECT_EQ(x.final_state.P, y.final_state.P);
    used += st[i].totals.common_used;
    links += st[i].links;
    frames += st[i].frames;
  }
  std::printf("range 1.6 m: %ld links over %ld robot-images, %ld CI updates\n", links, frames, used);
  EXPECT_GT(used, 0);
  EXPECT_LT(links, frames * static_cast<long>(N - 1)) << "the range should cut some links";
}
