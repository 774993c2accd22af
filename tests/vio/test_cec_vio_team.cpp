// CEC-VIO on a simulated team (vio_udel_gore's three robots, shortened) against a brute-force joint-state MSCKF
// written here: one covariance over all robots, transformed as the joint filter would (transition of one robot's
// IMU rows and columns, augmentation by the joint clone Jacobian, deletion), the feature Jacobians built directly from the camera model (project) into joint
// columns, the left nullspace of H_f from a full Householder QR (not Givens), no measurement compression, and the
// Joseph-form update. Shared with the code under test: the models only (IMU transition
// and noise, clone Jacobian, camera projection, triangulation, the chi-square quantile, the State's boxplus). The
// robots' local steps (propagation, cloning, marginalization) and the centre's updates on every lost or
// window-leaving feature (common features with all robots' tracks) must keep every P_ii, every
// P_ij = sigma_ij sigma_ji^T and every mean equal to the joint filter's.
#include <gtest/gtest.h>

#include <cstdio>
#include <map>

#include "coopnav/io/vio_scenario.hpp"
#include "coopnav/vio/camera_model.hpp"
#include "coopnav/vio/cec_vio.hpp"
#include "coopnav/vio/state_helper.hpp"
#include "coopnav/vio_sim/team.hpp"
#include "vio_test_data.hpp"

using namespace coopnav;
using namespace coopnav::vio;

namespace {

double rel(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) { return (a - b).norm() / std::max(1e-300, b.norm()); }

/// The joint filter's covariance and its robots' means (twins of the code's states; their own P is not used).
struct JointFilter {
  Eigen::MatrixXd P;
  std::vector<State> x;
  int offset(std::size_t i) const {
    int o = 0;
    for (std::size_t k = 0; k < i; ++k) o += x[k].size();
    return o;
  }
  int size() const { return static_cast<int>(P.rows()); }

  void propagate(std::size_t i, const Propagator& prop, double t) {
    Matrix15d Phi, Q;
    ImuState fej;
    x[i].imu = prop.propagate_mean(x[i].imu, x[i].imu_fej, x[i].time, t, &Phi, &Q, &fej);
    x[i].imu_fej = fej;
    x[i].time = t;
    // P <- F P F^T + Q with F = I except Phi on robot i's IMU block: its rows, then its columns.
    const int o = offset(i);
    P.middleRows(o, 15) = (Phi * P.middleRows(o, 15)).eval();
    P.middleCols(o, 15) = (P.middleCols(o, 15) * Phi.transpose()).eval();
    P.block<15, 15>(o, o) += Q;
  }
  void clone(std::size_t i, double t_cam, const Eigen::Vector3d& w_hat) {
    // P <- A P A^T, A = [I; J_i; I] inserting the clone's rows after robot i's block.
    const int n = size(), o = offset(i), ni = x[i].size(), at = o + ni;
    Eigen::MatrixXd Jn = Eigen::MatrixXd::Zero(6, n);
    Jn.middleCols(o, ni) = clone_jacobian(x[i], 0, w_hat);
    const Eigen::MatrixXd JP = Jn * P;  // 6 x n
    Eigen::MatrixXd P2(n + 6, n + 6);
    P2.topLeftCorner(at, at) = P.topLeftCorner(at, at);
    P2.topRightCorner(at, n - at) = P.topRightCorner(at, n - at);
    P2.bottomLeftCorner(n - at, at) = P.bottomLeftCorner(n - at, at);
    P2.bottomRightCorner(n - at, n - at) = P.bottomRightCorner(n - at, n - at);
    P2.block(at, 0, 6, at) = JP.leftCols(at);
    P2.block(at, at + 6, 6, n - at) = JP.rightCols(n - at);
    P2.block(0, at, at, 6) = JP.leftCols(at).transpose();
    P2.block(at + 6, at, n - at, 6) = JP.rightCols(n - at).transpose();
    P2.block<6, 6>(at, at) = JP * Jn.transpose();
    P = std::move(P2);
    augment_clone(x[i], 0, t_cam, w_hat);  // the mean's bookkeeping
  }
  void marginalize_oldest(std::size_t i) {
    const int n = size(), c = offset(i) + x[i].clone_index(0);
    std::vector<int> keep;
    for (int k = 0; k < n; ++k)
      if (k < c || k >= c + 6) keep.push_back(k);
    Eigen::MatrixXd P2(n - 6, n - 6);
    for (int a = 0; a < n - 6; ++a)
      for (int b = 0; b < n - 6; ++b) P2(a, b) = P(keep[a], keep[b]);
    P = P2;
    marginalize_oldest_clone(x[i]);
  }

  /// One feature's rows N^T r = N^T H dx + N^T n over the joint state, N from a full QR of H_f.
  bool feature_rows(const TeamFeature& f, const MsckfOptions& o, const std::map<int, std::size_t>& index,
                    Eigen::VectorXd& r_out, Eigen::MatrixXd& H_out) const {
    std::vector<RobotTrack> views;
    for (const auto& [id, tr] : f.tracks) views.push_back({&x[index.at(id)], &tr});
    int m = 0;
    for (const auto& v : views)
      for (const auto& ob : v.track->obs) m += v.state->find_clone(ob.t_cam) >= 0 ? 1 : 0;
    if (m < std::max(2, o.min_observations)) return false;
    const auto p_f = triangulate(views, o.triangulation);
    if (!p_f) return false;
    // Linearization point: with FEJ, the feature in the first observing clone (first robot listed) by the current
    // estimates, placed with that clone's first estimate.
    Eigen::Vector3d lin = *p_f;
    if (o.use_fej) {
      bool found = false;
      for (const auto& v : views) {
        for (const auto& ob : v.track->obs) {
          const int k = v.state->find_clone(ob.t_cam);
          if (k < 0 || found) continue;
          const Clone& a = v.state->clones[k];
          lin = jpl_to_rot(a.q_I_G_fej).transpose() * (jpl_to_rot(a.q_I_G) * (*p_f - a.p_G_I)) + a.p_G_I_fej;
          found = true;
        }
      }
    }
    Eigen::VectorXd r(2 * m);
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(2 * m, size()), H_f(2 * m, 3);
    int row = 0;
    for (const auto& [id, tr] : f.tracks) {
      const std::size_t i = index.at(id);
      const State& s = x[i];
      const int o0 = offset(i);
      for (const auto& ob : tr.obs) {
        const int k = s.find_clone(ob.t_cam);
        if (k < 0) continue;
        const Clone& c = s.clones[k];
        const CameraCalib& cal = s.cams[ob.cam];
        double depth = 0;
        const Eigen::Vector2d z = project(c.q_I_G, c.p_G_I, cal.q_C_I, cal.p_C_I, cal.model, cal.zeta, *p_f, nullptr, &depth);
        if (depth <= 0) return false;
        ProjectionJacobians J;
        project(o.use_fej ? c.q_I_G_fej : c.q_I_G, o.use_fej ? c.p_G_I_fej : c.p_G_I, cal.q_C_I, cal.p_C_I, cal.model,
                cal.zeta, lin, &J);
        r.segment<2>(row) = ob.uv - z;
        H.block<2, 3>(row, o0 + s.clone_index(k)) = J.d_z_d_theta_I;
        H.block<2, 3>(row, o0 + s.clone_index(k) + 3) = J.d_z_d_p_G_I;
        H.block<2, 3>(row, o0 + s.extrinsics_index(ob.cam)) = J.d_z_d_theta_C_I;
        H.block<2, 3>(row, o0 + s.extrinsics_index(ob.cam) + 3) = J.d_z_d_p_C_I;
        H.block<2, 8>(row, o0 + s.intrinsics_index(ob.cam)) = J.d_z_d_zeta;
        H_f.block<2, 3>(row, 0) = J.d_z_d_p_f;
        row += 2;
      }
    }
    const Eigen::HouseholderQR<Eigen::MatrixXd> qr(H_f);
    const Eigen::MatrixXd Q = qr.householderQ();
    const Eigen::MatrixXd N = Q.rightCols(2 * m - 3);  // left nullspace of H_f
    r_out = N.transpose() * r;
    H_out = N.transpose() * H;
    return true;
  }

  int update(const std::vector<TeamFeature>& features, const MsckfOptions& o, const std::map<int, std::size_t>& index) {
    const double s2 = o.pixel_sigma * o.pixel_sigma;
    std::vector<Eigen::VectorXd> rs;
    std::vector<Eigen::MatrixXd> Hs;
    int rows = 0;
    for (const auto& f : features) {
      Eigen::VectorXd r;
      Eigen::MatrixXd H;
      if (!feature_rows(f, o, index, r, H)) continue;
      const Eigen::MatrixXd S = H * P * H.transpose() + s2 * Eigen::MatrixXd::Identity(r.size(), r.size());
      if (!(r.dot(S.inverse() * r) < o.chi2_multiplier * chi2_threshold(static_cast<int>(r.size()), o.chi2_confidence)))
        continue;
      rows += static_cast<int>(r.size());
      rs.push_back(r);
      Hs.push_back(H);
    }
    if (rows == 0) return 0;
    Eigen::MatrixXd H(rows, size());
    Eigen::VectorXd r(rows);
    for (std::size_t k = 0, row = 0; k < rs.size(); row += rs[k].size(), ++k) {
      H.middleRows(row, rs[k].size()) = Hs[k];
      r.segment(row, rs[k].size()) = rs[k];
    }
    // K = P H^T S^-1 (S by Cholesky: the stacked rows are many, an explicit inverse would dominate the test's time).
    const Eigen::MatrixXd HP = H * P;
    Eigen::MatrixXd S = HP * H.transpose();
    S.diagonal().array() += s2;
    const Eigen::MatrixXd K = S.llt().solve(HP).transpose();
    const Eigen::MatrixXd IKH = Eigen::MatrixXd::Identity(size(), size()) - K * H;
    P = IKH * P * IKH.transpose() + s2 * K * K.transpose();  // Joseph form, R = s2 I
    P = 0.5 * (P + P.transpose()).eval();
    const Eigen::VectorXd dx = K * r;
    for (std::size_t i = 0; i < x.size(); ++i) x[i].boxplus(dx.segment(offset(i), x[i].size()));
    return static_cast<int>(rs.size());
  }
};

}  // namespace

TEST(CecVioTeam, ThreeRobotsEqualTheBruteForceJointMsckfFrameByFrame) {
  REQUIRE_DATA(vio_test::traj("udel_gore"));
  auto scenario = io::load_vio_scenario(std::string(COOPNAV_SOURCE_DIR) + "/configs/scenarios/vio_udel_gore.yaml");
  scenario.duration = 5.0;
  const auto team = vio_sim::make_team(scenario, 0);
  const std::size_t N = team.members.size();
  ASSERT_EQ(N, 3u);
  const MsckfOptions& o = team.options.msckf;
  const int max_clones = team.options.max_clones;

  std::vector<State> states;
  std::vector<CrossFactors> factors;
  std::vector<Propagator> props, ref_props;
  std::vector<FeatureDatabase> db(N);
  std::map<int, std::size_t> index;
  JointFilter ref;
  for (std::size_t i = 0; i < N; ++i) {
    states.push_back(team.members[i].initial);
    factors.emplace_back(states.back().size());
    props.emplace_back(team.options.noise, o.use_fej);
    ref_props.emplace_back(team.options.noise, o.use_fej);
    ref.x.push_back(team.members[i].initial);
    index[team.members[i].id] = i;
  }
  int n = 0;
  for (const auto& s : states) n += s.size();
  ref.P = Eigen::MatrixXd::Zero(n, n);
  for (std::size_t i = 0; i < N; ++i) ref.P.block(ref.offset(i), ref.offset(i), states[i].size(), states[i].size()) = states[i].P;
  std::vector<CecMember> members;
  for (std::size_t i = 0; i < N; ++i) members.push_back({team.members[i].id, &states[i], &factors[i]});

  std::vector<std::size_t> next_imu(N, 0);
  double worst = 0.0;
  int common = 0, independent = 0, used_code = 0, used_ref = 0, frames = 0;
  const std::size_t K = team.sims[0].frames().size();
  for (std::size_t k = 0; k < K; ++k) {
    std::map<std::uint64_t, TeamFeature> features;
    bool skip = false;
    for (std::size_t i = 0; i < N; ++i) {
      const auto& sim = team.sims[i];
      ASSERT_EQ(sim.frames().size(), K);
      const auto& f = sim.frames()[k];
      const double t_imu = f.t_cam + states[i].cams[0].t_offset;
      if (t_imu <= states[i].time) {
        skip = true;
        continue;
      }
      while (next_imu[i] < sim.imu().size() && sim.imu()[next_imu[i]].t <= t_imu + 0.02) {
        props[i].feed(sim.imu()[next_imu[i]]);
        ref_props[i].feed(sim.imu()[next_imu[i]++]);
      }
      const Eigen::Vector3d w_hat = cec_propagate(props[i], states[i], factors[i], t_imu);  // (12), (14)
      ref.propagate(i, ref_props[i], t_imu);
      cec_augment_clone(states[i], factors[i], 0, f.t_cam, w_hat);  // (15)
      ref.clone(i, f.t_cam, w_hat);
      db[i].add(f);
      auto lost = db[i].take_lost(f.t_cam);
      if (static_cast<int>(states[i].clones.size()) > max_clones) {
        for (auto& tr : db[i].take_observed_at(states[i].clones.front().t_cam)) lost.push_back(std::move(tr));
      }
      for (auto& tr : lost) {
        auto& tf = features[tr.id];
        tf.id = tr.id;
        tf.tracks.emplace_back(team.members[i].id, std::move(tr));
      }
    }
    if (skip) continue;
    ++frames;
    std::vector<TeamFeature> list;
    for (auto& [id, f] : features) {
      (f.tracks.size() > 1 ? common : independent) += 1;
      list.push_back(std::move(f));
    }
    used_code += joint_msckf_update(members, list, o).features_used;  // (16)-(19), (13)
    used_ref += ref.update(list, o, index);
    for (std::size_t i = 0; i < N; ++i) {
      while (static_cast<int>(states[i].clones.size()) > max_clones) {
        cec_marginalize_oldest_clone(states[i], factors[i]);
        ref.marginalize_oldest(i);
      }
      db[i].drop_older_than(states[i].clones.front().t_cam);
    }
    ASSERT_EQ(used_code, used_ref) << "frame " << k;
    for (std::size_t i = 0; i < N; ++i) {
      const int oi = ref.offset(i), ni = states[i].size();
      ASSERT_EQ(ref.x[i].size(), ni);
      const double e = rel(states[i].P, ref.P.block(oi, oi, ni, ni));
      worst = std::max(worst, e);
      ASSERT_LT(e, 1e-9) << "P_ii of robot " << team.members[i].id << " at frame " << k;
      ASSERT_LT((states[i].imu.p_G_I - ref.x[i].imu.p_G_I).norm(), 1e-9) << "frame " << k;
      ASSERT_LT((states[i].imu.q_I_G - ref.x[i].imu.q_I_G).norm(), 1e-9) << "frame " << k;
      for (std::size_t j = i + 1; j < N; ++j) {
        const int oj = ref.offset(j), nj = states[j].size();
        const Eigen::MatrixXd P_ij = cross_covariance(factors[i], members[i].id, factors[j], members[j].id);
        if (ref.P.block(oi, oj, ni, nj).norm() == 0.0) continue;  // before the first update
        const double c = rel(P_ij, ref.P.block(oi, oj, ni, nj));
        worst = std::max(worst, c);
        ASSERT_LT(c, 1e-9) << "P_" << members[i].id << members[j].id << " at frame " << k;
      }
    }
  }
  std::printf("%d frames, %d common and %d independent features (%d used): largest relative difference %.2e\n",
              frames, common, independent, used_code, worst);
  EXPECT_GT(frames, 40);
  EXPECT_GT(common, 50);
  EXPECT_GT(used_code, 100);
}
