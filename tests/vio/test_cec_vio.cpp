// CEC-VIO's state layer (vio/cec_vio.hpp, vio/cross_factors.hpp) against a brute-force joint-state filter written
// here: one joint covariance of all robots, transformed with explicit joint matrices (block-diagonal transition,
// an augmentation matrix for every clone, rows and columns deleted at a marginalization, the Joseph-form EKF
// update with an explicit inverse). Shared with the code under test: only the models (IMU transition and noise,
// clone Jacobian, the State's boxplus). A random interleaving of every robot's local steps and joint updates must
// keep each robot's P_ii and every P_ij = sigma_ij sigma_ji^T (13) equal to the joint filter's blocks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <map>

#include "coopnav/models/random.hpp"
#include "coopnav/vio/cec_centre.hpp"
#include "coopnav/vio/cec_vio.hpp"
#include "coopnav/vio/state_helper.hpp"
#include "vio_random.hpp"

using namespace coopnav;
using namespace coopnav::vio;
using vio_test::randn;
using vio_test::rel;
using vio_test::random_spd;

namespace {

/// One robot as the code under test holds it, and its twin for the reference (same means, P ignored).
struct Robot {
  int id;
  State state;
  CrossFactors factors;
  Propagator propagator;
  State twin;
  Propagator twin_propagator;
};

State make_state(models::Rng& rng, double t) {
  ImuState imu;
  imu.q_I_G = rot_to_jpl(exp_so3(Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal())));
  imu.p_G_I = 3.0 * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
  imu.v_G_I = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
  imu.b_g = 1e-3 * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
  imu.b_a = 1e-2 * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
  State s(t, imu, {CameraCalib{}}, {CameraOptions{}});  // time offset, extrinsics, intrinsics estimated: 30 entries
  s.imu_fej = s.imu;
  s.P = random_spd(rng, s.size(), 1e-3, 0.1);
  return s;
}

/// The joint filter: covariance over the robots' states concatenated in team order (each robot's clones at the
/// end of its own block).
struct JointReference {
  Eigen::MatrixXd P;
  std::vector<int> offset(const std::vector<Robot>& team, std::size_t i) const {
    int o = 0;
    for (std::size_t k = 0; k < i; ++k) o += team[k].twin.size();
    return {o, team[i].twin.size()};
  }
};

}  // namespace

TEST(CecVio, EveryRobotsBlocksEqualTheJointFilterThroughPropagationCloningMarginalizationAndUpdates) {
  models::Rng rng(20261221);
  const ImuNoise noise;
  std::vector<Robot> team;
  for (int id : {3, 1, 7}) {  // not in id order (the decomposition (13) puts P_ij at the lower id)
    State s = make_state(rng, 0.0);
    team.push_back(Robot{id, s, CrossFactors(s.size()), Propagator(noise, true), s, Propagator(noise, true)});
  }
  // IMU for 20 s at 200 Hz, different per robot.
  for (auto& r : team) {
    const Eigen::Vector3d w0(rng.normal(), rng.normal(), rng.normal()), a0(rng.normal(), rng.normal(), 9.81);
    for (int k = 0; k <= 4000; ++k) {
      const double t = k * 0.005;
      ImuSample s{t, 0.3 * w0 * std::sin(0.7 * t + r.id), a0 + Eigen::Vector3d(std::cos(t), std::sin(1.3 * t), 0.1)};
      r.propagator.feed(s);
      r.twin_propagator.feed(s);
    }
  }
  JointReference ref;
  int n = 0;
  for (const auto& r : team) n += r.state.size();
  ref.P = Eigen::MatrixXd::Zero(n, n);
  for (std::size_t i = 0, o = 0; i < team.size(); o += team[i].state.size(), ++i)
    ref.P.block(o, o, team[i].state.size(), team[i].state.size()) = team[i].state.P;

  double worst = 0.0;  // largest relative difference seen, printed at the end
  const auto check = [&](const std::string& after) {
    for (std::size_t i = 0; i < team.size(); ++i) {
      const auto [oi, ni] = std::pair{ref.offset(team, i)[0], ref.offset(team, i)[1]};
      ASSERT_EQ(team[i].state.size(), ni);
      worst = std::max(worst, rel(team[i].state.P, ref.P.block(oi, oi, ni, ni)));
      ASSERT_LT(rel(team[i].state.P, ref.P.block(oi, oi, ni, ni)), 1e-9) << "P_ii of robot " << team[i].id << " after " << after;
      ASSERT_LT((team[i].state.imu.p_G_I - team[i].twin.imu.p_G_I).norm(), 1e-9 * (1 + team[i].twin.imu.p_G_I.norm())) << after;
      ASSERT_LT((team[i].state.imu.q_I_G - team[i].twin.imu.q_I_G).norm(), 1e-9) << after;
      for (std::size_t j = i + 1; j < team.size(); ++j) {
        const auto [oj, nj] = std::pair{ref.offset(team, j)[0], ref.offset(team, j)[1]};
        const Eigen::MatrixXd P_ij = cross_covariance(team[i].factors, team[i].id, team[j].factors, team[j].id);
        const Eigen::MatrixXd R_ij = ref.P.block(oi, oj, ni, nj);
        if (R_ij.norm() == 0) {
          ASSERT_EQ(P_ij.norm(), 0.0) << after;
        } else {
          worst = std::max(worst, rel(P_ij, R_ij));
          ASSERT_LT(rel(P_ij, R_ij), 1e-9) << "P_" << team[i].id << team[j].id << " after " << after;
        }
      }
    }
  };

  double t = 0.0;
  int updates = 0, clones = 0, marginalized = 0;
  for (int op = 0; op < 120; ++op) {
    const double u = rng.uniform();
    if (u < 0.7) {
      // One robot: propagate to the next image time, clone, marginalize past 5 clones (local, no message).
      const std::size_t i = rng.index(team.size());
      Robot& r = team[i];
      t = std::max(t, r.state.time) + 0.1;
      const Eigen::Vector3d w_hat = cec_propagate(r.propagator, r.state, r.factors, t);
      {  // reference: P <- F P F^T + Q with F = I except robot i's IMU block
        Matrix15d Phi, Q;
        ImuState fej;
        const ImuState x = r.twin_propagator.propagate_mean(r.twin.imu, r.twin.imu_fej, r.twin.time, t, &Phi, &Q, &fej);
        r.twin.imu = x;
        r.twin.imu_fej = fej;
        r.twin.time = t;
        const int oi = ref.offset(team, i)[0];
        Eigen::MatrixXd F = Eigen::MatrixXd::Identity(n, n);
        F.block<15, 15>(oi, oi) = Phi;
        Eigen::MatrixXd Qj = Eigen::MatrixXd::Zero(n, n);
        Qj.block<15, 15>(oi, oi) = Q;
        ref.P = F * ref.P * F.transpose() + Qj;
      }
      check("propagation of robot " + std::to_string(r.id));
      {  // clone: P <- A P A^T, A inserting J_i's rows after robot i's block
        const auto [oi, ni] = std::pair{ref.offset(team, i)[0], ref.offset(team, i)[1]};
        const Eigen::MatrixXd J = clone_jacobian(r.twin, 0, w_hat);
        Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n + 6, n);
        A.topLeftCorner(oi + ni, oi + ni).setIdentity();
        A.block(oi + ni, oi, 6, ni) = J;
        A.bottomRightCorner(n - oi - ni, n - oi - ni).setIdentity();
        ref.P = A * ref.P * A.transpose();
        n += 6;
        augment_clone(r.twin, 0, t - 0.001, w_hat);
      }
      cec_augment_clone(r.state, r.factors, 0, t - 0.001, w_hat);
      ++clones;
      check("clone of robot " + std::to_string(r.id));
      if (r.state.clones.size() > 5) {
        const int oi = ref.offset(team, i)[0];
        const int c = oi + r.twin.clone_index(0);
        std::vector<int> keep;
        for (int k = 0; k < n; ++k)
          if (k < c || k >= c + 6) keep.push_back(k);
        Eigen::MatrixXd P2(n - 6, n - 6);
        for (int a = 0; a < n - 6; ++a)
          for (int b = 0; b < n - 6; ++b) P2(a, b) = ref.P(keep[a], keep[b]);
        ref.P = P2;
        n -= 6;
        marginalize_oldest_clone(r.twin);
        cec_marginalize_oldest_clone(r.state, r.factors);
        ++marginalized;
        check("marginalization of robot " + std::to_string(r.id));
      }
    } else {
      // A joint update touching two robots' states (a common feature), residuals from a random error.
      const std::size_t a = rng.index(team.size()), b = (a + 1 + rng.index(team.size() - 1)) % team.size();
      const int m = 6;
      Eigen::MatrixXd H = Eigen::MatrixXd::Zero(m, n);
      for (std::size_t k : {a, b}) {
        const auto o = ref.offset(team, k);
        H.block(0, o[0], m, o[1]) = randn(rng, m, o[1]);
      }
      const Eigen::VectorXd r = 1e-2 * randn(rng, m, 1);
      const Eigen::MatrixXd R = random_spd(rng, m, 1e-2, 0.1);
      std::vector<CecMember> members;
      for (auto& x : team) members.push_back({x.id, &x.state, &x.factors});
      joint_update(members, H, r, R);
      {  // reference: Joseph form with an explicit inverse
        const Eigen::MatrixXd S = H * ref.P * H.transpose() + R;
        const Eigen::MatrixXd K = ref.P * H.transpose() * S.inverse();
        const Eigen::MatrixXd IKH = Eigen::MatrixXd::Identity(n, n) - K * H;
        ref.P = IKH * ref.P * IKH.transpose() + K * R * K.transpose();
        const Eigen::VectorXd dx = K * r;
        for (std::size_t k = 0; k < team.size(); ++k) {
          const auto o = ref.offset(team, k);
          team[k].twin.boxplus(dx.segment(o[0], o[1]));
        }
      }
      ++updates;
      check("joint update " + std::to_string(updates));
    }
  }
  std::printf("%d joint updates, %d clones, %d marginalizations: largest relative difference from the joint filter %.2e\n",
              updates, clones, marginalized, worst);
  EXPECT_GT(updates, 20);
  EXPECT_GT(clones, 50);
  EXPECT_GT(marginalized, 20);
}

TEST(CecVio, FactorStorageGrowsLinearlyWithTheTeam) {
  // After one joint update every robot holds one factor per other robot: (N - 1) n_i x n_j doubles at the lower
  // id, (N - 1) identities at the higher; the total over the team is O(N^2), per robot O(N).
  models::Rng rng(5);
  for (int N : {2, 4, 8}) {
    std::vector<State> states;
    std::vector<CrossFactors> factors;
    for (int i = 0; i < N; ++i) {
      states.push_back(make_state(rng, 0.0));
      factors.emplace_back(states.back().size());
    }
    std::vector<CecMember> team;
    for (int i = 0; i < N; ++i) team.push_back({i, &states[i], &factors[i]});
    const int n = states[0].size(), m = 3;
    const Eigen::MatrixXd H = randn(rng, m, n * N);
    joint_update(team, H, Eigen::VectorXd::Zero(m), Eigen::MatrixXd::Identity(m, m));
    for (int i = 0; i < N; ++i) {
      EXPECT_EQ(factors[i].all().size(), static_cast<std::size_t>(N - 1));
      EXPECT_EQ(factors[i].bytes(), static_cast<std::size_t>((N - 1) * n * n) * sizeof(double)) << "N " << N;
    }
  }
}

TEST(CecVio, ABadUpdateIsRefusedAndChangesNoStateAndNoFactor) {
  models::Rng rng(9);
  std::vector<State> states{make_state(rng, 0.0), make_state(rng, 0.0)};
  std::vector<CrossFactors> factors{CrossFactors(states[0].size()), CrossFactors(states[1].size())};
  std::vector<CecMember> team{{1, &states[0], &factors[0]}, {2, &states[1], &factors[1]}};
  const int n = states[0].size() + states[1].size();
  joint_update(team, randn(rng, 4, n), 1e-2 * randn(rng, 4, 1), Eigen::MatrixXd::Identity(4, 4));  // correlates them
  const auto states_before = states;
  const auto f0 = factors[0].of(2), f1 = factors[1].of(1);
  const auto refused = [&](const Eigen::MatrixXd& H, const Eigen::VectorXd& r, const Eigen::MatrixXd& R,
                           const std::string& words) {
    try {
      joint_update(team, H, r, R);
      ADD_FAILURE() << "no error, expected one naming " << words;
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
    for (int i = 0; i < 2; ++i) {
      EXPECT_EQ(states[i].P, states_before[i].P);
      EXPECT_EQ(states[i].imu.p_G_I, states_before[i].imu.p_G_I);
    }
    EXPECT_EQ(factors[0].of(2), f0);
    if (factors[1].has(1)) {
      EXPECT_EQ(factors[1].of(1), f1);
    }
  };
  Eigen::MatrixXd H = randn(rng, 4, n);
  const Eigen::VectorXd r = randn(rng, 4, 1);
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(4, 4);
  Eigen::MatrixXd H_nan = H;
  H_nan(2, 7) = std::nan("");
  refused(H_nan, r, I, "non-finite");
  refused(randn(rng, 4, n - 1), r, I, "for a joint state of");
  refused(H, r, -I, "not symmetric positive definite");
  // A factor that one robot lost (e.g. a malformed message from the centre) is named, nothing changes.
  factors[1].erase(1);
  refused(H, r, I, "only robot 1 holds a factor");
  EXPECT_THROW(factors[0].set(2, Eigen::MatrixXd::Zero(3, 3)), std::invalid_argument);  // wrong rows
}

namespace {

CameraFrame frame(double t, std::initializer_list<std::uint64_t> ids) {
  CameraFrame f;
  f.t_cam = t;
  for (auto id : ids) f.observations.push_back({id, Eigen::Vector2d(100.0 + id, 50.0)});
  return f;
}

std::vector<std::uint64_t> ids(const std::vector<TeamFeature>& fs) {
  std::vector<std::uint64_t> out;
  for (const auto& f : fs) out.push_back(f.id);
  return out;
}

}  // namespace

TEST(CecFeatureCentre, SelectsFeaturesByThePapersRules) {
  // Robots 1 and 2, window of 4 clones. Feature 10: robot 1 only; 20: both; 30: both, robot 2 keeps it longer.
  CecFeatureCentre c(4);
  c.add(1, frame(0.1, {10, 20, 30}));
  c.add(2, frame(0.1, {20, 30}));
  const auto window = [](double latest, bool full, double oldest) { return RobotWindow{latest, full, oldest}; };
  EXPECT_TRUE(c.take_ready({{1, window(0.1, false, 0.1)}, {2, window(0.1, false, 0.1)}}).empty());  // all tracked
  // t = 0.2: robot 1 loses 10 and 30, robot 2 keeps 30 and loses 20; robot 1 keeps 20.
  c.add(1, frame(0.2, {20}));
  c.add(2, frame(0.2, {30}));
  // 10 (independent, lost) is ready; 30 lost in robot 1 only and 20 lost in robot 2 only are not.
  const auto r1 = c.take_ready({{1, window(0.2, false, 0.1)}, {2, window(0.2, false, 0.1)}});
  EXPECT_EQ(ids(r1), (std::vector<std::uint64_t>{10}));
  ASSERT_EQ(r1[0].tracks.size(), 1u);
  EXPECT_EQ(r1[0].tracks[0].first, 1);
  // t = 0.3: robot 1 loses 20 too -> lost in all associated robots.
  c.add(1, frame(0.3, {}));
  c.add(2, frame(0.3, {30}));
  const auto r2 = c.take_ready({{1, window(0.3, false, 0.1)}, {2, window(0.3, false, 0.1)}});
  ASSERT_EQ(ids(r2), (std::vector<std::uint64_t>{20}));
  ASSERT_EQ(r2[0].tracks.size(), 2u);  // both robots' tracks, ascending id
  EXPECT_EQ(r2[0].tracks[0].first, 1);
  EXPECT_EQ(r2[0].tracks[1].first, 2);
  EXPECT_EQ(r2[0].tracks[0].second.obs.size(), 2u);
  EXPECT_EQ(r2[0].tracks[1].second.obs.size(), 1u);
  // Feature 30: lost in robot 1, still tracked by robot 2 (3 observations); its 4th reaches the maximum length.
  EXPECT_TRUE(c.take_ready({{1, window(0.3, false, 0.1)}, {2, window(0.3, false, 0.1)}}).empty());
  c.add(2, frame(0.4, {30}));
  EXPECT_EQ(ids(c.take_ready({{1, window(0.4, false, 0.1)}, {2, window(0.4, false, 0.1)}})),
            (std::vector<std::uint64_t>{30}));
  EXPECT_EQ(c.size(), 0u);
  // A common feature holding the oldest clone of a full window in any robot is used before it is marginalized.
  c.add(1, frame(1.0, {40}));
  c.add(2, frame(1.1, {40}));
  c.add(2, frame(1.2, {40}));
  EXPECT_TRUE(c.take_ready({{1, window(1.0, false, 1.0)}, {2, window(1.2, false, 1.1)}}).empty());
  EXPECT_EQ(ids(c.take_ready({{1, window(1.0, true, 1.0)}, {2, window(1.2, false, 1.1)}})),
            (std::vector<std::uint64_t>{40}));
  // An independent feature at the oldest clone of a full window, too; and dropping old observations.
  c.add(1, frame(2.0, {50, 60}));
  c.add(1, frame(2.1, {60}));
  EXPECT_EQ(ids(c.take_ready({{1, window(2.1, true, 2.0)}})), (std::vector<std::uint64_t>{50, 60}));
  c.add(1, frame(3.0, {70}));
  c.add(1, frame(3.1, {70, 80}));
  c.drop_older_than(1, 3.05);
  EXPECT_EQ(c.size(), 2u);
  const auto r3 = c.take_ready({{1, window(3.2, false, 3.1)}});  // both lost at 3.2
  ASSERT_EQ(ids(r3), (std::vector<std::uint64_t>{70, 80}));
  EXPECT_EQ(r3[0].tracks[0].second.obs.size(), 1u);  // the observation at 3.0 was dropped
}
