#include "coopnav/vio/cec_vio.hpp"

#include <algorithm>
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

namespace {

void require_finite_system(const Eigen::MatrixXd& H, const Eigen::VectorXd& r) {
  if (!H.allFinite() || !r.allFinite()) throw std::invalid_argument("CEC-VIO update: non-finite H, r or R");
}

/// (19)'s result back to the robots: each x_i <- x_i (+) dx_i, P_ii <- P+_ii, and every new P+_ij decomposed by
/// (13): sigma_ij = P+_ij at the member with the lower id, sigma_ji = I at the other.
void write_back(const std::vector<CecMember>& team, const std::vector<int>& off, const Eigen::VectorXd& dx,
                const Eigen::MatrixXd& P_new) {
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

/// Rows of a linear system over some columns of the joint error state: the full H is zero outside `cols`.
struct SparseRows {
  std::vector<Eigen::Index> cols;  ///< ascending joint columns
  Eigen::MatrixXd H;               ///< rows x cols.size()
  Eigen::VectorXd r;
  bool upper = false;              ///< H is square upper triangular (compressed by QR): triangular products
};

/// Rows `rows` of the symmetric P of which only the lower triangle is current: P(r, c) for c <= r from row r, the rest
/// from column r (the same numbers as after copying the lower triangle up).
Eigen::MatrixXd symmetric_rows(const Eigen::MatrixXd& P, const std::vector<Eigen::Index>& rows) {
  const Eigen::Index n = P.cols();
  Eigen::MatrixXd out(static_cast<Eigen::Index>(rows.size()), n);
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const Eigen::Index r = rows[k], i = static_cast<Eigen::Index>(k);
    out.row(i).head(r + 1) = P.row(r).head(r + 1);
    out.row(i).tail(n - r - 1) = P.col(r).tail(n - r - 1).transpose();
  }
  return out;
}

/// (19) with H given as blocks of rows, each over its own columns, R = sigma2 I, the blocks' noises independent.
/// The blocks are applied one after another, which for one linearization is the same update as all at once:
/// each block's residual is taken at the estimate the blocks before it produced (r_b - H_b dx), and its
/// P+ = P - W^T W with W = L^-1 H_b P, S_b = H_b P H_b^T + R_b = L L^T. Then S and W are per block (m_b^2, not
/// m^2) and the products with H touch only the block's columns. Only P's lower triangle is updated between blocks
/// (symmetric_rows reads it), the upper one is copied once at the end. P is the joint covariance (16); it and the
/// robots change only at the end, so an exception (S not positive definite, non-finite input) leaves everything as
/// it was.
void sparse_joint_update(const std::vector<CecMember>& team, const std::vector<int>& off, Eigen::MatrixXd P,
                         const std::vector<SparseRows>& blocks, double sigma2) {
  const Eigen::Index n = off.back();
  for (const auto& b : blocks) require_finite_system(b.H, b.r);
  Eigen::VectorXd dx = Eigen::VectorXd::Zero(n);
  for (const auto& b : blocks) {
    const Eigen::Index m = b.H.rows();
    if (m == 0) continue;
    const Eigen::MatrixXd P_rows = symmetric_rows(P, b.cols);  // P(cols, :)
    // H P (m x n) and S = H P H^T + R; a compressed H is upper triangular, which halves both products.
    Eigen::MatrixXd HP(m, n), S(m, m);
    const auto upper = b.H.triangularView<Eigen::Upper>();
    if (b.upper) {
      HP.noalias() = upper * P_rows;
      S.noalias() = Eigen::MatrixXd(HP(Eigen::all, b.cols)) * upper.transpose();
    } else {
      HP.noalias() = b.H * P_rows;
      S.noalias() = HP(Eigen::all, b.cols) * b.H.transpose();
    }
    S.diagonal().array() += sigma2;
    S = 0.5 * (S + S.transpose()).eval();
    const Eigen::LLT<Eigen::MatrixXd> llt(S);
    if (llt.info() != Eigen::Success) throw std::runtime_error("CEC-VIO update: S is not positive definite");
    llt.matrixL().solveInPlace(HP);  // W = L^-1 H P, m x n
    const Eigen::VectorXd dx_cols = dx(b.cols);
    const Eigen::VectorXd r = b.r - (b.upper ? Eigen::VectorXd(upper * dx_cols) : Eigen::VectorXd(b.H * dx_cols));
    dx.noalias() += HP.transpose() * llt.matrixL().solve(r);  // K r = P H^T S^-1 r
    P.selfadjointView<Eigen::Lower>().rankUpdate(HP.transpose(), -1.0);  // P - P H^T S^-1 H P
  }
  P.triangularView<Eigen::StrictlyUpper>() = P.transpose();
  write_back(team, off, dx, P);
}

}  // namespace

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
  require_finite_system(H, r);
  if (!R.allFinite()) throw std::invalid_argument("CEC-VIO update: non-finite H, r or R");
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
  write_back(team, off, dx, P_new);  // nothing has changed before this
}

namespace {

std::size_t member_index(const std::vector<CecMember>& team, int id) {
  for (std::size_t i = 0; i < team.size(); ++i) {
    if (team[i].id == id) return i;
  }
  throw std::invalid_argument("CEC-VIO feature: robot " + std::to_string(id) + " is not in the team");
}

/// joint_feature_system over the columns the feature touches only (its robots' clones and calibration); the
/// Givens rotations of (18) leave zero columns zero, so this is the full system without its zero columns.
/// `robots`: the members (indices into team) whose rows it holds.
bool feature_rows(const std::vector<CecMember>& team, const std::vector<int>& off, const TeamFeature& feature,
                  const MsckfOptions& options, SparseRows& out, std::vector<std::size_t>& robots) {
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
  struct RobotRows {
    Eigen::VectorXd r;
    Eigen::MatrixXd Hx, Hf;
    std::vector<Eigen::Index> local_cols;  // this robot's columns that its rows touch
    std::size_t member = 0;
  };
  std::vector<RobotRows> parts;
  int rows = 0;
  for (std::size_t v = 0; v < views.size(); ++v) {
    bool any = false;
    for (const auto& o : views[v].track->obs) any = any || views[v].state->find_clone(o.t_cam) >= 0;
    if (!any) continue;  // this robot's observations are all older than its window
    RobotRows p;
    if (!feature_linear_system(*views[v].state, *views[v].track, *p_f, *lin, options.use_fej, p.r, p.Hx, p.Hf, 1))
      return false;
    for (Eigen::Index c = 0; c < p.Hx.cols(); ++c) {
      if (!p.Hx.col(c).isZero(0.0)) p.local_cols.push_back(c);
    }
    p.member = member_index(team, feature.tracks[v].first);
    rows += static_cast<int>(p.r.size());
    parts.push_back(std::move(p));
  }
  if (rows <= 3) return false;
  std::sort(parts.begin(), parts.end(), [&](const RobotRows& a, const RobotRows& b) { return off[a.member] < off[b.member]; });
  out.cols.clear();
  robots.clear();
  for (const auto& p : parts) {
    robots.push_back(p.member);
    for (auto c : p.local_cols) out.cols.push_back(off[p.member] + c);  // (17): the robot's own columns
  }
  Eigen::MatrixXd H_f(rows, 3);
  out.H.setZero(rows, static_cast<Eigen::Index>(out.cols.size()));
  out.r.resize(rows);
  Eigen::Index row = 0, col = 0;
  for (const auto& p : parts) {
    const auto m = p.r.size();
    const auto w = static_cast<Eigen::Index>(p.local_cols.size());
    out.r.segment(row, m) = p.r;
    H_f.middleRows(row, m) = p.Hf;
    out.H.block(row, col, m, w) = p.Hx(Eigen::all, p.local_cols);
    row += m;
    col += w;
  }
  nullspace_project_givens(H_f, out.H, out.r);  // (18)
  return true;
}

}  // namespace

bool joint_feature_system(const std::vector<CecMember>& team, const TeamFeature& feature, const MsckfOptions& options,
                          Eigen::VectorXd& r, Eigen::MatrixXd& H) {
  const auto off = joint_offsets(team);
  SparseRows rows;
  std::vector<std::size_t> robots;
  if (!feature_rows(team, off, feature, options, rows, robots)) return false;
  r = std::move(rows.r);
  H.setZero(rows.H.rows(), off.back());
  H(Eigen::all, rows.cols) = rows.H;
  return true;
}

MsckfStats joint_msckf_update(const std::vector<CecMember>& team, const std::vector<TeamFeature>& features,
                              const MsckfOptions& options) {
  MsckfStats stats;
  const auto off = joint_offsets(team);
  const Eigen::MatrixXd P = joint_covariance(team);  // (16)
  const double sigma2 = options.pixel_sigma * options.pixel_sigma;
  // Rows grouped for compression: one group per robot for its independent features (only its columns), one for
  // the common features. Compressing each group by QR (an orthogonal transform of its rows) leaves the update
  // (19) unchanged and keeps H block-sparse.
  std::vector<std::vector<SparseRows>> groups(team.size() + 1);
  for (const auto& f : features) {
    ++stats.features_in;
    SparseRows fr;
    std::vector<std::size_t> robots;
    if (!feature_rows(team, off, f, options, fr, robots)) {
      ++stats.rejected_triangulation;
      continue;
    }
    // Chi-square gate: S = H P H^T + sigma^2 I over the columns the feature touches.
    const Eigen::MatrixXd P_f = P(fr.cols, fr.cols);  // gathered once: a product with an indexed view is slow
    const Eigen::MatrixXd HP = fr.H * P_f;
    Eigen::MatrixXd S = HP * fr.H.transpose();
    S.diagonal().array() += sigma2;
    const double d2 = fr.r.dot(S.llt().solve(fr.r));
    if (!(d2 < options.chi2_multiplier * chi2_threshold(static_cast<int>(fr.r.size()), options.chi2_confidence))) {
      ++stats.rejected_chi2;
      continue;
    }
    stats.rows += static_cast<int>(fr.r.size());
    ++stats.features_used;
    groups[robots.size() == 1 ? robots.front() : team.size()].push_back(std::move(fr));
  }
  std::vector<SparseRows> blocks;
  for (auto& group : groups) {
    if (group.empty()) continue;
    SparseRows b;
    Eigen::Index rows = 0;
    for (const auto& fr : group) {
      b.cols.insert(b.cols.end(), fr.cols.begin(), fr.cols.end());
      rows += fr.H.rows();
    }
    std::sort(b.cols.begin(), b.cols.end());
    b.cols.erase(std::unique(b.cols.begin(), b.cols.end()), b.cols.end());
    b.H.setZero(rows, static_cast<Eigen::Index>(b.cols.size()));
    b.r.resize(rows);
    Eigen::Index row = 0;
    for (const auto& fr : group) {
      for (std::size_t c = 0; c < fr.cols.size(); ++c) {
        const auto at = std::lower_bound(b.cols.begin(), b.cols.end(), fr.cols[c]) - b.cols.begin();
        b.H.block(row, at, fr.H.rows(), 1) = fr.H.col(static_cast<Eigen::Index>(c));
      }
      b.r.segment(row, fr.r.size()) = fr.r;
      row += fr.H.rows();
    }
    b.upper = b.H.rows() > b.H.cols();  // then compress_measurements leaves R of the QR, square upper triangular
    compress_measurements(b.H, b.r);
    blocks.push_back(std::move(b));
  }
  sparse_joint_update(team, off, P, blocks, sigma2);  // (19), (13)
  return stats;
}

}  // namespace coopnav::vio
