#include "coopnav/vio/cec_vio.hpp"

#include <set>
#include <stdexcept>
#include <string>

#include "coopnav/vio/state_helper.hpp"

namespace coopnav::vio {

Eigen::Vector3d cec_propagate(Propagator& propagator, State& state, CrossFactors& factors, double t) {
  if (factors.rows() != state.size()) throw std::invalid_argument("cec_propagate: factors do not fit the state");
  Matrix15d Phi;
  const Eigen::Vector3d w_hat = propagator.propagate(state, t, &Phi);  // (12)
  factors.propagate(Phi);                                               // (14)
  return w_hat;
}

void cec_augment_clone(State& state, CrossFactors& factors, int cam, double t_cam, const Eigen::Vector3d& w_hat) {
  if (factors.rows() != state.size()) throw std::invalid_argument("cec_augment_clone: factors do not fit the state");
  factors.augment(clone_jacobian(state, cam, w_hat));  // the J of (15), before the state grows
  augment_clone(state, cam, t_cam, w_hat);
}

void cec_marginalize_oldest_clone(State& state, CrossFactors& factors) {
  if (factors.rows() != state.size()) throw std::invalid_argument("cec_marginalize: factors do not fit the state");
  if (state.clones.empty()) return;
  factors.drop_rows(state.clone_index(0), State::kCloneSize);
  marginalize_oldest_clone(state);
}

std::vector<int> joint_offsets(const std::vector<CecMember>& team) {
  std::vector<int> off;
  int n = 0;
  std::set<int> ids;
  for (const auto& m : team) {
    if (!m.state || !m.factors) throw std::invalid_argument("CEC-VIO: robot " + std::to_string(m.id) + " has no state");
    if (!ids.insert(m.id).second) throw std::invalid_argument("CEC-VIO: robot " + std::to_string(m.id) + " listed twice");
    if (m.factors->rows() != m.state->size())
      throw std::invalid_argument("CEC-VIO: robot " + std::to_string(m.id) + "'s factors have " +
                                  std::to_string(m.factors->rows()) + " rows, its state " +
                                  std::to_string(m.state->size()));
    off.push_back(n);
    n += m.state->size();
  }
  off.push_back(n);
  return off;
}

Eigen::MatrixXd joint_covariance(const std::vector<CecMember>& team) {
  const auto off = joint_offsets(team);
  Eigen::MatrixXd P(off.back(), off.back());
  for (std::size_t a = 0; a < team.size(); ++a) {
    const int na = team[a].state->size();
    P.block(off[a], off[a], na, na) = team[a].state->P;
    for (std::size_t b = a + 1; b < team.size(); ++b) {
      const int nb = team[b].state->size();
      const Eigen::MatrixXd P_ab = cross_covariance(*team[a].factors, team[a].id, *team[b].factors, team[b].id);  // (16)
      P.block(off[a], off[b], na, nb) = P_ab;
      P.block(off[b], off[a], nb, na) = P_ab.transpose();
    }
  }
  return P;
}

void joint_update(const std::vector<CecMember>& team, const Eigen::MatrixXd& H, const Eigen::VectorXd& r,
                  const Eigen::MatrixXd& R) {
  const Eigen::MatrixXd P = joint_covariance(team);  // validates the team
  const auto off = joint_offsets(team);
  const int n = off.back();
  const auto m = r.size();
  if (H.cols() != n || H.rows() != m || R.rows() != m || R.cols() != m)
    throw std::invalid_argument("CEC-VIO update: H is " + std::to_string(H.rows()) + "x" + std::to_string(H.cols()) +
                                ", r " + std::to_string(m) + ", R " + std::to_string(R.rows()) + "x" +
                                std::to_string(R.cols()) + " for a joint state of " + std::to_string(n));
  if (!H.allFinite() || !r.allFinite() || !R.allFinite()) throw std::invalid_argument("CEC-VIO update: non-finite H, r or R");
  if (m == 0) return;
  if ((R - R.transpose()).cwiseAbs().maxCoeff() > 1e-12 * std::max(1.0, R.cwiseAbs().maxCoeff()) ||
      R.llt().info() != Eigen::Success)
    throw std::invalid_argument("CEC-VIO update: R is not symmetric positive definite");
  // (19): K = P H^T S^-1, P+ = P - K S K^T = P - P H^T S^-1 H P.
  const Eigen::MatrixXd PHt = P * H.transpose();
  Eigen::MatrixXd S = H * PHt + R;
  S = 0.5 * (S + S.transpose()).eval();
  const Eigen::LLT<Eigen::MatrixXd> llt(S);
  if (llt.info() != Eigen::Success) throw std::runtime_error("CEC-VIO update: S is not positive definite");
  const Eigen::MatrixXd Kt = llt.solve(PHt.transpose());
  const Eigen::VectorXd dx = Kt.transpose() * r;
  Eigen::MatrixXd P_new = P - PHt * Kt;
  P_new = 0.5 * (P_new + P_new.transpose()).eval();
  // Nothing has changed so far; now each robot's part goes back, and (13) decomposes the cross terms again.
  for (std::size_t a = 0; a < team.size(); ++a) {
    State& s = *team[a].state;
    const int na = s.size();
    s.P = P_new.block(off[a], off[a], na, na);
    s.boxplus(dx.segment(off[a], na));
  }
  for (std::size_t a = 0; a < team.size(); ++a) {
    for (std::size_t b = a + 1; b < team.size(); ++b) {
      const bool a_low = team[a].id < team[b].id;
      const std::size_t lo = a_low ? a : b, hi = a_low ? b : a;
      const int n_lo = team[lo].state->size(), n_hi = team[hi].state->size();
      team[lo].factors->set(team[hi].id, P_new.block(off[lo], off[hi], n_lo, n_hi));  // sigma_lo,hi = P_lo,hi
      team[hi].factors->set(team[lo].id, Eigen::MatrixXd::Identity(n_hi, n_hi));     // sigma_hi,lo = I
    }
  }
}

namespace {

std::size_t member_index(const std::vector<CecMember>& team, int id) {
  for (std::size_t i = 0; i < team.size(); ++i) {
    if (team[i].id == id) return i;
  }
  throw std::invalid_argument("CEC-VIO feature: robot " + std::to_string(id) + " is not in the team");
}

}  // namespace

bool joint_feature_system(const std::vector<CecMember>& team, const TeamFeature& feature, const MsckfOptions& options,
                          Eigen::VectorXd& r, Eigen::MatrixXd& H) {
  const auto off = joint_offsets(team);
  std::vector<RobotTrack> views;
  int observations = 0;
  for (const auto& [id, track] : feature.tracks) {
    const State& s = *team[member_index(team, id)].state;
    views.push_back({&s, &track});
    for (const auto& o : track.obs) observations += s.find_clone(o.t_cam) >= 0 ? 1 : 0;
  }
  if (observations < std::max(2, options.min_observations)) return false;
  const auto p_f = triangulate(views, options.triangulation);
  if (!p_f) return false;
  // One linearization point for every robot's rows (the first robot with a clone of the feature anchors it).
  std::optional<Eigen::Vector3d> lin = *p_f;
  if (options.use_fej) {
    lin.reset();
    for (const auto& v : views) {
      if ((lin = fej_feature_point(*v.state, *v.track, *p_f))) break;
    }
    if (!lin) return false;
  }
  std::vector<Eigen::VectorXd> rs;
  std::vector<Eigen::MatrixXd> Hxs, Hfs;
  std::vector<std::size_t> who;
  int rows = 0;
  for (std::size_t v = 0; v < views.size(); ++v) {
    Eigen::VectorXd r_i;
    Eigen::MatrixXd Hx_i, Hf_i;
    bool any = false;
    for (const auto& o : views[v].track->obs) any = any || views[v].state->find_clone(o.t_cam) >= 0;
    if (!any) continue;  // this robot's observations are all older than its window
    if (!feature_linear_system(*views[v].state, *views[v].track, *p_f, *lin, options.use_fej, r_i, Hx_i, Hf_i, 1))
      return false;
    rows += static_cast<int>(r_i.size());
    rs.push_back(std::move(r_i));
    Hxs.push_back(std::move(Hx_i));
    Hfs.push_back(std::move(Hf_i));
    who.push_back(member_index(team, feature.tracks[v].first));
  }
  Eigen::MatrixXd H_f(rows, 3);
  H.setZero(rows, off.back());
  r.resize(rows);
  for (std::size_t k = 0, row = 0; k < rs.size(); row += static_cast<std::size_t>(rs[k].size()), ++k) {
    const auto m = rs[k].size();
    r.segment(static_cast<Eigen::Index>(row), m) = rs[k];
    H_f.middleRows(static_cast<Eigen::Index>(row), m) = Hfs[k];
    H.block(static_cast<Eigen::Index>(row), off[who[k]], m, Hxs[k].cols()) = Hxs[k];  // (17), robot's own columns
  }
  if (rows <= 3) return false;
  nullspace_project_givens(H_f, H, r);  // (18)
  return true;
}

MsckfStats joint_msckf_update(const std::vector<CecMember>& team, const std::vector<TeamFeature>& features,
                              const MsckfOptions& options) {
  MsckfStats stats;
  const Eigen::MatrixXd P = joint_covariance(team);  // (16)
  const double sigma2 = options.pixel_sigma * options.pixel_sigma;
  std::vector<Eigen::MatrixXd> Hs;
  std::vector<Eigen::VectorXd> rs;
  int rows = 0;
  for (const auto& f : features) {
    ++stats.features_in;
    Eigen::VectorXd r;
    Eigen::MatrixXd H;
    if (!joint_feature_system(team, f, options, r, H)) {
      ++stats.rejected_triangulation;
      continue;
    }
    // S = H P H^T over the columns the feature touches (its robots' clones and calibration), not the joint state.
    std::vector<Eigen::Index> cols;
    for (Eigen::Index c = 0; c < H.cols(); ++c) {
      if (!H.col(c).isZero(0.0)) cols.push_back(c);
    }
    const Eigen::MatrixXd Hc = H(Eigen::all, cols);
    Eigen::MatrixXd S = Hc * P(cols, cols) * Hc.transpose();
    S.diagonal().array() += sigma2;
    const double d2 = r.dot(S.llt().solve(r));
    if (!(d2 < options.chi2_multiplier * chi2_threshold(static_cast<int>(r.size()), options.chi2_confidence))) {
      ++stats.rejected_chi2;
      continue;
    }
    rows += static_cast<int>(r.size());
    Hs.push_back(std::move(H));
    rs.push_back(std::move(r));
    ++stats.features_used;
  }
  stats.rows = rows;
  if (rows == 0) return stats;
  Eigen::MatrixXd H(rows, P.cols());
  Eigen::VectorXd r(rows);
  for (std::size_t k = 0, row = 0; k < Hs.size(); row += static_cast<std::size_t>(rs[k].size()), ++k) {
    H.middleRows(static_cast<Eigen::Index>(row), Hs[k].rows()) = Hs[k];
    r.segment(static_cast<Eigen::Index>(row), rs[k].size()) = rs[k];
  }
  compress_measurements(H, r);
  joint_update(team, H, r, sigma2 * Eigen::MatrixXd::Identity(r.size(), r.size()));  // (19)
  return stats;
}

}  // namespace coopnav::vio
