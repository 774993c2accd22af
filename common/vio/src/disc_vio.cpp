#include "coopnav/vio/disc_vio.hpp"

#include "coopnav/vio/state_helper.hpp"

#include <Eigen/Jacobi>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <stdexcept>

namespace coopnav::vio {

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

constexpr double kStampTolerance = 1e-7;  // as State::find_clone

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

std::string dims(const Eigen::MatrixXd& M) { return std::to_string(M.rows()) + "x" + std::to_string(M.cols()); }

/// The Givens rotations of nullspace_project_givens (updater_msckf.cpp), keeping every row: H_f zeroed below row 3.
/// H_x is rotated in row-major storage (each rotation combines two contiguous rows): the same arithmetic per entry.
void givens_zero_below_top(Eigen::MatrixXd& H_f, Eigen::MatrixXd& H_x, Eigen::VectorXd& r) {
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  RowMajor H = H_x;
  const Eigen::Index m = H_f.rows();
  for (Eigen::Index c = 0; c < H_f.cols(); ++c) {
    for (Eigen::Index i = m - 1; i > c; --i) {
      Eigen::JacobiRotation<double> G;
      G.makeGivens(H_f(i - 1, c), H_f(i, c));
      H_f.applyOnTheLeft(i - 1, i, G.adjoint());
      H.applyOnTheLeft(i - 1, i, G.adjoint());
      r.applyOnTheLeft(i - 1, i, G.adjoint());
    }
  }
  H_x = H;
}

int total_size(const std::vector<StateVariable>& vars) {
  int n = 0;
  for (const auto& v : vars) n += v.size;
  return n;
}

/// The columns of `vars` of a matrix over the whole error state, side by side.
Eigen::MatrixXd gather_columns(const Eigen::MatrixXd& M, const std::vector<StateVariable>& vars) {
  Eigen::MatrixXd out(M.rows(), total_size(vars));
  int c = 0;
  for (const auto& v : vars) {
    out.middleCols(c, v.size) = M.middleCols(v.offset, v.size);
    c += v.size;
  }
  return out;
}

/// The entries of `vars` of a vector over the whole error state, one after the other.
Eigen::VectorXd gather_entries(const Eigen::VectorXd& x, const std::vector<StateVariable>& vars) {
  Eigen::VectorXd out(total_size(vars));
  int c = 0;
  for (const auto& v : vars) {
    out.segment(c, v.size) = x.segment(v.offset, v.size);
    c += v.size;
  }
  return out;
}

/// P_i[:, vars] H_i^T (n x m): the columns gathered once, then one product.
Eigen::MatrixXd covariance_times_jacobian_t(const Eigen::MatrixXd& P, const std::vector<StateVariable>& vars,
                                            const Eigen::MatrixXd& H) {
  Eigen::MatrixXd PHt(P.rows(), H.rows());
  PHt.noalias() = gather_columns(P, vars) * H.transpose();
  return PHt;
}

/// H_i P_i[vars, vars] H_i^T from PHt = P_i[:, vars] H_i^T.
Eigen::MatrixXd jacobian_times(const Eigen::MatrixXd& H, const std::vector<StateVariable>& vars,
                               const Eigen::MatrixXd& PHt) {
  Eigen::MatrixXd rows(total_size(vars), PHt.cols());
  int c = 0;
  for (const auto& v : vars) {
    rows.middleRows(c, v.size) = PHt.middleRows(v.offset, v.size);
    c += v.size;
  }
  Eigen::MatrixXd HPHt(H.rows(), PHt.cols());
  HPHt.noalias() = H * rows;
  return HPHt;
}

void check_system(const Eigen::MatrixXd& P_i, const CiSystem& s) {
  const auto m = s.r.size();
  if (P_i.rows() != P_i.cols()) throw std::invalid_argument("DISC-VIO CI update: P_i is " + dims(P_i) + ", not square");
  if (s.H_i.rows() != m || s.H_i.cols() != total_size(s.vars_i))
    throw std::invalid_argument("DISC-VIO CI update: H_i is " + dims(s.H_i) + " for " + std::to_string(m) +
                                " rows and " + std::to_string(total_size(s.vars_i)) + " columns of robot i's variables");
  for (const auto& v : s.vars_i) {
    if (v.size <= 0 || v.offset < 0 || v.end() > P_i.rows())
      throw std::invalid_argument("DISC-VIO CI update: robot i's variable [" + std::to_string(v.offset) + ", " +
                                  std::to_string(v.end()) + ") is outside its state of " + std::to_string(P_i.rows()));
  }
  if (s.R.rows() != m || s.R.cols() != m)
    throw std::invalid_argument("DISC-VIO CI update: R is " + dims(s.R) + " for " + std::to_string(m) + " rows");
  for (std::size_t l = 0; l < s.neighbours.size(); ++l) {
    const auto& t = s.neighbours[l];
    if (t.H.rows() != m || t.P.rows() != t.H.cols() || t.P.cols() != t.H.cols())
      throw std::invalid_argument("DISC-VIO CI update: neighbour " + std::to_string(l) + " has H " + dims(t.H) +
                                  " and P " + dims(t.P) + " for " + std::to_string(m) + " rows");
    if (!t.H.allFinite() || !t.P.allFinite())
      throw std::invalid_argument("DISC-VIO CI update: neighbour " + std::to_string(l) + " has a non-finite H or P");
  }
  if (!P_i.allFinite() || !s.H_i.allFinite() || !s.r.allFinite() || !s.R.allFinite())
    throw std::invalid_argument("DISC-VIO CI update: non-finite P_i, H_i, r or R");
}

/// The pieces of (28)-(29) that do not depend on the weights, for evaluating tr(P_i+) at many weights.
struct TraceObjective {
  double trace_P = 0.0;
  Eigen::MatrixXd A_i;               // H_i P_i H_i^T
  std::vector<Eigen::MatrixXd> A_j;  // H_j P_j H_j^T
  Eigen::MatrixXd G;                 // H_i P_i P_i H_i^T
  Eigen::MatrixXd R;

  TraceObjective(const Eigen::MatrixXd& P_i, const CiSystem& s) : R(s.R) {
    const Eigen::MatrixXd PHt = covariance_times_jacobian_t(P_i, s.vars_i, s.H_i);
    trace_P = P_i.trace();
    A_i = jacobian_times(s.H_i, s.vars_i, PHt);
    G = PHt.transpose() * PHt;
    for (const auto& t : s.neighbours) A_j.push_back(t.H * t.P * t.H.transpose());
  }
  /// tr(P_i+) for ω_i and ω_j = (1 - ω_i)/L.
  double operator()(double omega_i) const {
    const double L = static_cast<double>(A_j.size());
    const double omega_j = (1.0 - omega_i) / L;
    Eigen::MatrixXd S = A_i / omega_i + R;
    for (const auto& A : A_j) S += A / omega_j;
    const Eigen::LLT<Eigen::MatrixXd> llt(0.5 * (S + S.transpose()));
    if (llt.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
    return trace_P / omega_i - llt.solve(G).trace() / (omega_i * omega_i);  // tr of (28)
  }
};

}  // namespace

// ---------------------------------------------------------------------------------------------------------------

FeatureSplit split_feature_system(Eigen::MatrixXd H_f, Eigen::MatrixXd H_x, Eigen::VectorXd r) {
  if (H_f.cols() != 3) throw std::invalid_argument("split_feature_system: H_f is " + dims(H_f) + ", needs 3 columns");
  if (H_x.rows() != H_f.rows() || r.size() != H_f.rows())
    throw std::invalid_argument("split_feature_system: H_f is " + dims(H_f) + ", H_x " + dims(H_x) + ", r " +
                                std::to_string(r.size()));
  givens_zero_below_top(H_f, H_x, r);  // (21)
  const Eigen::Index m = H_f.rows(), t = std::min<Eigen::Index>(3, m);
  FeatureSplit s;
  s.r_top = r.head(t);
  s.H_x_top = H_x.topRows(t);
  s.H_f_top = H_f.topRows(t);
  s.r_bottom = r.tail(m - t);
  s.H_x_bottom = H_x.bottomRows(m - t);
  s.H_f_bottom = H_f.bottomRows(m - t);
  return s;
}

TopSystem feature_top(const Eigen::MatrixXd& H_f, const Eigen::MatrixXd& H_x, const Eigen::VectorXd& r) {
  if (H_f.cols() != 3) throw std::invalid_argument("feature_top: H_f is " + dims(H_f) + ", needs 3 columns");
  if (H_x.rows() != H_f.rows() || r.size() != H_f.rows())
    throw std::invalid_argument("feature_top: H_f is " + dims(H_f) + ", H_x " + dims(H_x) + ", r " +
                                std::to_string(r.size()));
  const Eigen::Index m = H_f.rows(), t = std::min<Eigen::Index>(3, m);
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(H_f);
  // Q_1: the first t columns of Q, an orthonormal basis of H_f's columns; Q_1^T H_f is upper triangular.
  const Eigen::MatrixXd Q1 = qr.householderQ() * Eigen::MatrixXd::Identity(m, t);
  TopSystem top;
  top.H_x.noalias() = Q1.transpose() * H_x;
  top.r.noalias() = Q1.transpose() * r;
  top.H_f = qr.matrixQR().topRows(t).triangularView<Eigen::Upper>();
  return top;
}

ProjectedCommonSystem stack_and_project(const std::vector<TopSystem>& tops) {
  Eigen::Index rows = 0, cols = 0;
  for (std::size_t o = 0; o < tops.size(); ++o) {
    const auto& t = tops[o];
    if (t.H_f.cols() != 3 || t.H_f.rows() != t.r.size() || t.H_x.rows() != t.r.size())
      throw std::invalid_argument("stack_and_project: top " + std::to_string(o) + " has r " +
                                  std::to_string(t.r.size()) + ", H_x " + dims(t.H_x) + ", H_f " + dims(t.H_f));
    rows += t.r.size();
    cols += t.H_x.cols();
  }
  ProjectedCommonSystem out;
  if (rows <= 3) {
    out.r.resize(0);
    for (const auto& t : tops) out.H.emplace_back(0, t.H_x.cols());
    return out;
  }
  // (24): r̄ = [r_i1; r_j1,1; ...], H̄_x = Diag(H_i1,x, H_j1,1,x, ...), H̄_f = [H_i1,f; H_j1,1,f; ...].
  Eigen::VectorXd r(rows);
  Eigen::MatrixXd H_x = Eigen::MatrixXd::Zero(rows, cols), H_f(rows, 3);
  for (Eigen::Index o = 0, row = 0, col = 0; o < static_cast<Eigen::Index>(tops.size()); ++o) {
    const auto& t = tops[static_cast<std::size_t>(o)];
    r.segment(row, t.r.size()) = t.r;
    H_f.middleRows(row, t.r.size()) = t.H_f;
    H_x.block(row, col, t.H_x.rows(), t.H_x.cols()) = t.H_x;
    row += t.r.size();
    col += t.H_x.cols();
  }
  nullspace_project_givens(H_f, H_x, r);  // (25): the rows of the left nullspace of H̄_f
  out.r = std::move(r);
  for (Eigen::Index o = 0, col = 0; o < static_cast<Eigen::Index>(tops.size()); ++o) {
    const auto c = tops[static_cast<std::size_t>(o)].H_x.cols();
    out.H.push_back(H_x.middleCols(col, c));
    col += c;
  }
  return out;
}

// ---------------------------------------------------------------------------------------------------------------

CiWeights fixed_ci_weights(int neighbours, double neighbour_weight) {
  if (neighbours < 0) throw std::invalid_argument("fixed_ci_weights: negative number of neighbours");
  if (neighbours > 0 && !(neighbour_weight > 0.0))
    throw std::invalid_argument("fixed_ci_weights: the neighbour weight must be positive, got " + num(neighbour_weight));
  CiWeights w;
  w.omega_j.assign(static_cast<std::size_t>(neighbours), neighbour_weight);
  w.omega_i = 1.0 - neighbours * neighbour_weight;  // ω_i = 1 − Σ ω_j (Sec. V)
  if (!(w.omega_i > 0.0))
    throw std::invalid_argument("fixed_ci_weights: " + std::to_string(neighbours) + " neighbours of weight " +
                                num(neighbour_weight) + " leave robot i the weight " + num(w.omega_i));
  return w;
}

double ci_posterior_trace(const Eigen::MatrixXd& P_i, const CiSystem& system, double omega_i) {
  check_system(P_i, system);
  if (system.neighbours.empty() || !(omega_i > 0.0 && omega_i < 1.0))
    throw std::invalid_argument("ci_posterior_trace: needs a neighbour and 0 < ω_i < 1, got ω_i = " + num(omega_i));
  return TraceObjective(P_i, system)(omega_i);
}

CiWeights trace_optimal_ci_weights(const Eigen::MatrixXd& P_i, const CiSystem& system, const CiOptions& options) {
  check_system(P_i, system);
  const int L = static_cast<int>(system.neighbours.size());
  if (L == 0) return fixed_ci_weights(0, options.neighbour_weight);
  const TraceObjective f(P_i, system);
  // Along the line ω_j = (1 − ω_i)/L, parametrized by s = log(1 − ω_i).
  const auto F = [&](double s) { return f(1.0 - std::exp(s)); };
  const double s_lo = std::log(1e-4), s_hi = std::log(1.0 - 1e-4);
  const int n = std::max(3, options.grid_points);
  std::vector<double> grid(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) grid[static_cast<std::size_t>(k)] = s_lo + (s_hi - s_lo) * k / (n - 1);
  int best_k = 0;
  double best_s = grid[0], best_f = F(grid[0]);
  for (int k = 1; k < n; ++k) {
    const double v = F(grid[static_cast<std::size_t>(k)]);
    if (v < best_f) {
      best_k = k;
      best_s = grid[static_cast<std::size_t>(k)];
      best_f = v;
    }
  }
  // Golden section between the best grid point's neighbours.
  double a = grid[static_cast<std::size_t>(std::max(0, best_k - 1))];
  double b = grid[static_cast<std::size_t>(std::min(n - 1, best_k + 1))];
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = b - g * (b - a), d = a + g * (b - a), fc = F(c), fd = F(d);
  for (int it = 0; it < options.golden_iterations; ++it) {
    if (fc < fd) {  // the minimum is in [a, d]
      b = d;
      d = c;
      fd = fc;
      c = b - g * (b - a);
      fc = F(c);
    } else {  // in [c, b]
      a = c;
      c = d;
      fc = fd;
      d = a + g * (b - a);
      fd = F(d);
    }
  }
  if (fc < best_f) {
    best_s = c;
    best_f = fc;
  }
  if (fd < best_f) {
    best_s = d;
    best_f = fd;
  }
  double omega_i = 1.0 - std::exp(best_s);
  // The paper's fixed weights are a candidate too (they lie on the same line): never worse than them.
  const double fixed_omega_i = 1.0 - L * options.neighbour_weight;
  if (fixed_omega_i > 0.0 && f(fixed_omega_i) <= best_f) omega_i = fixed_omega_i;
  CiWeights w;
  w.omega_i = omega_i;
  w.omega_j.assign(static_cast<std::size_t>(L), (1.0 - omega_i) / L);
  return w;
}

CiWeights ci_weights(const Eigen::MatrixXd& P_i, const CiSystem& system, const CiOptions& options) {
  if (options.weighting == CiWeighting::kTraceOptimal) return trace_optimal_ci_weights(P_i, system, options);
  return fixed_ci_weights(static_cast<int>(system.neighbours.size()), options.neighbour_weight);
}

namespace {

void check_weights(const CiSystem& system, const CiWeights& w) {
  const std::size_t L = system.neighbours.size();
  if (w.omega_j.size() != L)
    throw std::invalid_argument("DISC-VIO CI update: " + std::to_string(w.omega_j.size()) + " neighbour weights for " +
                                std::to_string(L) + " neighbours");
  double sum = w.omega_i;
  bool positive = w.omega_i > 0.0;
  for (double o : w.omega_j) {
    sum += o;
    positive = positive && o > 0.0;
  }
  if (!positive || !(std::abs(sum - 1.0) < 1e-9))
    throw std::invalid_argument("DISC-VIO CI update: the weights must be positive and sum to 1 (26), they sum to " +
                                num(sum));
}

/// The products of (27)-(29) that do not depend on the weights: P_i H̄'_i^T, A_i = H̄'_i P_i H̄'_i^T and
/// A_j = H̄'_j P_j H̄'_j^T per neighbour. Computed once, they give S of any weights and of any subset of the rows.
struct CiTerms {
  Eigen::MatrixXd PHt;               // n x m
  Eigen::MatrixXd A_i;               // m x m
  std::vector<Eigen::MatrixXd> A_j;  // m x m each
};

CiTerms ci_terms(const Eigen::MatrixXd& P_i, const CiSystem& system) {
  CiTerms t;
  t.PHt = covariance_times_jacobian_t(P_i, system.vars_i, system.H_i);  // P_i H̄'_i^T
  t.A_i = jacobian_times(system.H_i, system.vars_i, t.PHt);
  for (const auto& nb : system.neighbours) t.A_j.push_back(nb.H * nb.P * nb.H.transpose());
  return t;
}

/// (29): S = A_i/ω_i + R + Σ_j A_j/ω_j over the rows `rows` of the terms (all of them if empty); `terms_of[l]`
/// is the term of the system's neighbour l.
Eigen::MatrixXd ci_innovation_covariance(const CiTerms& t, const std::vector<Eigen::Index>& rows,
                                         const std::vector<std::size_t>& terms_of, const Eigen::MatrixXd& R,
                                         const CiWeights& w) {
  const auto sub = [&](const Eigen::MatrixXd& A) -> Eigen::MatrixXd {
    if (rows.empty()) return A;
    return A(rows, rows);
  };
  Eigen::MatrixXd S = sub(t.A_i) / w.omega_i + R;
  for (std::size_t l = 0; l < terms_of.size(); ++l) S.noalias() += sub(t.A_j[terms_of[l]]) / w.omega_j[l];
  return 0.5 * (S + S.transpose());
}

/// (27), (28) from S = L L^T of (29) and PHt = P_i H̄'_i^T: with W = L^-1 H̄'_i P_i,
/// P_i H̄'_i^T S^-1 r' = W^T L^-1 r' and P_i H̄'_i^T S^-1 H̄'_i P_i = W^T W.
CiUpdate ci_finish(const Eigen::MatrixXd& P_i, const Eigen::MatrixXd& PHt, Eigen::MatrixXd S, const Eigen::VectorXd& r,
                   const CiWeights& w) {
  const Eigen::LLT<Eigen::MatrixXd> llt(S);
  if (llt.info() != Eigen::Success) throw std::runtime_error("DISC-VIO CI update: S of (29) is not positive definite");
  CiUpdate u;
  const Eigen::MatrixXd W = llt.matrixL().solve(PHt.transpose());
  const Eigen::VectorXd v = llt.matrixL().solve(r);
  u.dx_i = (W.transpose() * v) / w.omega_i;  // (27)
  u.P_i = P_i / w.omega_i;                   // (28), as a symmetric rank-m downdate
  u.P_i.selfadjointView<Eigen::Lower>().rankUpdate(W.transpose(), -1.0 / (w.omega_i * w.omega_i));
  u.P_i.triangularView<Eigen::StrictlyUpper>() = u.P_i.transpose();
  u.mahalanobis2 = v.squaredNorm();
  u.S = std::move(S);
  u.weights = w;
  return u;
}

std::vector<std::size_t> each_term(std::size_t L) {
  std::vector<std::size_t> all(L);
  for (std::size_t l = 0; l < L; ++l) all[l] = l;
  return all;
}

}  // namespace

CiUpdate ci_update(const Eigen::MatrixXd& P_i, const CiSystem& system, const CiWeights& w) {
  check_system(P_i, system);
  check_weights(system, w);
  const CiTerms t = ci_terms(P_i, system);
  return ci_finish(P_i, t.PHt, ci_innovation_covariance(t, {}, each_term(t.A_j.size()), system.R, w), system.r, w);
}

// ---------------------------------------------------------------------------------------------------------------

int reply_covariance_size(const std::vector<CameraOptions>& cam_options, std::size_t clones) {
  int d = State::kCloneSize * static_cast<int>(clones);
  for (const auto& o : cam_options) d += (o.estimate_extrinsics ? 6 : 0) + (o.estimate_intrinsics ? 8 : 0);
  return d;
}

std::size_t reply_wire_bytes(const NeighbourReply& r) {
  const std::size_t d = static_cast<std::size_t>(r.P.rows()) * static_cast<std::size_t>(r.P.cols());
  std::size_t obs = 0;
  for (const auto& t : r.tracks) obs += t.obs.size();
  return 4                                       // robot
         + r.cams.size() * (16 * 8 + 3 * 4 + 3)  // t_offset, q, p, zeta; model, width, height; three flags
         + r.clones.size() * 15 * 8              // t_cam, q, p, q_fej, p_fej
         + r.tracks.size() * (8 + 4)             // feature id, number of observations
         + obs * (3 * 8 + 4)                     // t_cam, u, v; camera
         + 2 * 4 + d * 8;                        // the covariance as a Matrix
}

std::optional<NeighbourReply> make_neighbour_reply(int robot, const State& state,
                                                   const std::map<std::uint64_t, FeatureTrack>& observations,
                                                   const std::vector<FeatureRequest>& requests, int* left_out) {
  NeighbourReply r;
  r.robot = robot;
  std::set<int> clone_positions;
  int omitted = 0;
  std::vector<FeatureRequest> sorted = requests;
  std::sort(sorted.begin(), sorted.end(), [](const FeatureRequest& a, const FeatureRequest& b) { return a.feature < b.feature; });
  for (const auto& q : sorted) {
    const auto it = observations.find(q.feature);
    FeatureTrack t;
    t.id = q.feature;
    if (it != observations.end()) {
      for (const auto& o : it->second.obs) {
        const int k = state.find_clone(o.t_cam);
        const bool asked = std::any_of(q.stamps.begin(), q.stamps.end(),
                                       [&](double s) { return std::abs(s - o.t_cam) < kStampTolerance; });
        if (k < 0 || !asked) continue;
        t.obs.push_back(o);
        clone_positions.insert(k);
      }
    }
    if (t.obs.empty()) {
      ++omitted;
      continue;
    }
    std::stable_sort(t.obs.begin(), t.obs.end(),
                     [](const TrackObservation& a, const TrackObservation& b) { return a.t_cam < b.t_cam; });
    r.tracks.push_back(std::move(t));
  }
  if (left_out) *left_out = omitted;
  if (r.tracks.empty()) return std::nullopt;
  r.cams = state.cams;
  std::vector<StateVariable> vars;
  for (int c = 0; c < state.num_cams(); ++c) {
    r.cam_options.push_back(state.cam_options(c));
    if (auto v = extrinsics_variable(state, c)) vars.push_back(*v);
    if (auto v = intrinsics_variable(state, c)) vars.push_back(*v);
  }
  for (int k : clone_positions) {  // ascending position = oldest first
    r.clones.push_back(state.clones[static_cast<std::size_t>(k)]);
    vars.push_back({state.clone_index(k), State::kCloneSize});
  }
  r.P = marginal_covariance(state, vars);
  return r;
}

void validate_reply(const NeighbourReply& r, const std::vector<std::uint64_t>& features, int self,
                    const std::vector<int>& team) {
  const std::string what = "DISC-VIO: reply of robot " + std::to_string(r.robot) + " to robot " + std::to_string(self) + ": ";
  const auto fail = [&](const std::string& why) { throw std::invalid_argument(what + why); };
  if (r.robot == self) fail("a robot does not answer itself");
  if (std::find(team.begin(), team.end(), r.robot) == team.end()) fail("robot " + std::to_string(r.robot) + " is not in the team");
  if (r.cams.empty() || r.cams.size() != r.cam_options.size())
    fail(std::to_string(r.cams.size()) + " cameras and " + std::to_string(r.cam_options.size()) + " camera options");
  const auto unit = [](const JplQuat& q) { return q.allFinite() && std::abs(q.norm() - 1.0) < 1e-6; };
  for (std::size_t c = 0; c < r.cams.size(); ++c) {
    const auto& cal = r.cams[c];
    if (!std::isfinite(cal.t_offset) || !unit(cal.q_C_I) || !cal.p_C_I.allFinite() || !cal.zeta.allFinite())
      fail("camera " + std::to_string(c) + " has a non-finite value or a non-unit rotation");
  }
  if (r.clones.empty()) fail("no clone");
  for (std::size_t k = 0; k < r.clones.size(); ++k) {
    const auto& c = r.clones[k];
    if (!std::isfinite(c.t_cam) || !unit(c.q_I_G) || !unit(c.q_I_G_fej) || !c.p_G_I.allFinite() ||
        !c.p_G_I_fej.allFinite())
      fail("clone " + std::to_string(k) + " (t_cam " + num(c.t_cam) + ") has a non-finite value or a non-unit rotation");
    if (k > 0 && !(c.t_cam > r.clones[k - 1].t_cam + kStampTolerance))
      fail("clone times are not strictly increasing at clone " + std::to_string(k) + " (t_cam " + num(c.t_cam) + ")");
  }
  if (r.tracks.empty()) fail("no track");
  std::set<std::uint64_t> ids;
  for (const auto& t : r.tracks) {
    const std::string f = "feature " + std::to_string(t.id) + ": ";
    if (std::find(features.begin(), features.end(), t.id) == features.end()) fail(f + "robot " + std::to_string(self) + " did not ask about it");
    if (!ids.insert(t.id).second) fail(f + "two tracks");
    if (t.obs.empty()) fail(f + "no observation");
    for (const auto& o : t.obs) {
      if (o.cam < 0 || o.cam >= static_cast<int>(r.cams.size())) fail(f + "an observation of unknown camera " + std::to_string(o.cam));
      if (!std::isfinite(o.t_cam) || !o.uv.allFinite()) fail(f + "an observation has a non-finite time or pixel");
      const bool has_clone = std::any_of(r.clones.begin(), r.clones.end(),
                                         [&](const Clone& c) { return std::abs(c.t_cam - o.t_cam) < kStampTolerance; });
      if (!has_clone)
        fail(f + "the observation at t_cam " + num(o.t_cam) + " has no clone in the reply (a clone robot " +
             std::to_string(r.robot) + " no longer holds)");
    }
  }
  const int d = reply_covariance_size(r.cam_options, r.clones.size());
  if (r.P.rows() != d || r.P.cols() != d)
    fail("the covariance is " + dims(r.P) + ", expected " + std::to_string(d) + "x" + std::to_string(d) + " (" +
         std::to_string(r.clones.size()) + " clones and the estimated calibration)");
  if (!r.P.allFinite()) fail("the covariance has a non-finite entry");
  const double scale = std::max(1.0, r.P.cwiseAbs().maxCoeff());
  if ((r.P - r.P.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale) fail("the covariance is not symmetric");
  for (int a = 0; a < d; ++a) {
    if (!(r.P(a, a) >= 0.0)) fail("the covariance has a negative variance at " + std::to_string(a));
    for (int b = 0; b < a; ++b) {
      if (r.P(a, b) * r.P(a, b) > r.P(a, a) * r.P(b, b) * (1.0 + 1e-9) + 1e-300)
        fail("the covariance is not positive semi-definite (entry " + std::to_string(a) + "," + std::to_string(b) + ")");
    }
  }
}

// ---------------------------------------------------------------------------------------------------------------

DiscUpdater::DiscUpdater(int self, std::vector<int> team, DiscOptions options)
    : self_(self), team_(std::move(team)), options_(std::move(options)) {}

namespace {

/// The geometry of a neighbour from its reply: a State with its calibration and clones (layout: IMU (15, unused),
/// per camera extrinsics and intrinsics as estimated, clones), so that column c >= 15 is column c - 15 of the reply's P.
State reply_view(const NeighbourReply& r) {
  std::vector<CameraOptions> opts = r.cam_options;
  for (auto& o : opts) o.estimate_time_offset = false;  // the feature's Jacobian does not touch it
  State view(0.0, ImuState{}, r.cams, opts);
  view.clones.assign(r.clones.begin(), r.clones.end());
  return view;
}

/// The variables of `s` that a track's rows touch: the estimated extrinsics and intrinsics of the cameras it was seen
/// with, then the clones that saw it, oldest first. `shift` is subtracted from every offset.
std::vector<StateVariable> touched_variables(const State& s, const FeatureTrack& track, int shift = 0) {
  std::vector<char> cams(s.cams.size(), 0), clones(s.clones.size(), 0);  // flags, read in index order
  for (const auto& o : track.obs) {
    const int k = s.find_clone(o.t_cam);
    if (k < 0 || o.cam < 0 || o.cam >= static_cast<int>(cams.size())) continue;
    cams[static_cast<std::size_t>(o.cam)] = 1;
    clones[static_cast<std::size_t>(k)] = 1;
  }
  std::vector<StateVariable> vars;
  for (int c = 0; c < static_cast<int>(cams.size()); ++c) {
    if (!cams[static_cast<std::size_t>(c)]) continue;
    if (auto v = extrinsics_variable(s, c)) vars.push_back({v->offset - shift, v->size});
    if (auto v = intrinsics_variable(s, c)) vars.push_back({v->offset - shift, v->size});
  }
  for (int k = 0; k < static_cast<int>(clones.size()); ++k)
    if (clones[static_cast<std::size_t>(k)]) vars.push_back({s.clone_index(k) - shift, State::kCloneSize});
  return vars;
}

Eigen::MatrixXd sub_covariance(const Eigen::MatrixXd& P, const std::vector<StateVariable>& vars) {
  std::vector<Eigen::Index> index;  // P's rows and columns of the variables, in their order
  index.reserve(static_cast<std::size_t>(total_size(vars)));
  for (const auto& v : vars)
    for (int k = 0; k < v.size; ++k) index.push_back(v.offset + k);
  return P(index, index);
}

/// r^T (H P H^T + sigma² I)^-1 r < threshold: the MSCKF's gate (updater_msckf.cpp).
bool below_threshold(double d2, Eigen::Index rows, const MsckfOptions& o) {
  return d2 < o.chi2_multiplier * chi2_threshold(static_cast<int>(rows), o.chi2_confidence);
}

/// One common feature's (25) at robot i, before any update: robot i's rows over vars_i, each neighbour's over the
/// variables of its reply that the feature touches (in the reply's P).
struct FeatureCi {
  Eigen::VectorXd r;
  std::vector<StateVariable> vars_i;
  Eigen::MatrixXd H_i;
  struct Term {
    std::size_t reply = 0;
    std::vector<StateVariable> vars;  ///< in the reply's P
    Eigen::MatrixXd H;
  };
  std::vector<Term> terms;
};

}  // namespace

DiscStats DiscUpdater::update(State& state, const std::vector<FeatureTrack>& independent,
                              const std::vector<FeatureTrack>& common, const std::vector<NeighbourReply>& replies) const {
  std::vector<std::uint64_t> asked;
  for (const auto& t : common) asked.push_back(t.id);
  std::set<int> from;
  for (const auto& rep : replies) {
    validate_reply(rep, asked, self_, team_);
    if (!from.insert(rep.robot).second)
      throw std::invalid_argument("DISC-VIO: robot " + std::to_string(self_) + " has two replies of robot " +
                                  std::to_string(rep.robot) + " at one image");
  }
  const MsckfOptions& mo = options_.msckf;
  const double sigma2 = mo.pixel_sigma * mo.pixel_sigma;
  DiscStats st;
  st.replies = static_cast<int>(replies.size());
  for (const auto& rep : replies) st.reply_bytes += reply_wire_bytes(rep);
  std::vector<Eigen::MatrixXd> Hs;
  std::vector<Eigen::VectorXd> rs;
  int rows = 0;
  const auto push_rows = [&](Eigen::MatrixXd H, Eigen::VectorXd r) {
    rows += static_cast<int>(r.size());
    Hs.push_back(std::move(H));
    rs.push_back(std::move(r));
  };
  // An independent feature: the standard MSCKF rows (17)-(19), gated, as MsckfUpdater::update takes them.
  const auto add_independent = [&](const FeatureTrack& tr) {
    Eigen::VectorXd r;
    Eigen::MatrixXd H_x;
    if (msckf_track_rows(state, tr, mo, st.independent, r, H_x)) push_rows(std::move(H_x), std::move(r));
  };
  auto t0 = Clock::now();
  for (const auto& tr : independent) add_independent(tr);
  st.ms_independent = ms_since(t0);
  t0 = Clock::now();

  // The neighbours' geometry, once per reply; each feature's tracks in the replies.
  std::vector<State> views;
  views.reserve(replies.size());
  for (const auto& rep : replies) views.push_back(reply_view(rep));
  std::vector<FeatureCi> features;
  for (const auto& tr : common) {
    std::vector<std::pair<std::size_t, const FeatureTrack*>> theirs;  // (reply, track)
    for (std::size_t l = 0; l < replies.size(); ++l) {
      for (const auto& t : replies[l].tracks)
        if (t.id == tr.id) theirs.emplace_back(l, &t);
    }
    if (theirs.empty()) {  // no neighbour answered for it: robot i's own track alone
      add_independent(tr);
      continue;
    }
    ++st.common_in;
    std::vector<RobotTrack> tracks{{&state, &tr}};
    int observations = 0;
    for (const auto& o : tr.obs) observations += state.find_clone(o.t_cam) >= 0 ? 1 : 0;
    if (observations == 0) {  // robot i holds no clone of it any more
      ++st.common_rejected_triangulation;
      continue;
    }
    for (const auto& [l, t] : theirs) {
      tracks.push_back({&views[l], t});
      observations += static_cast<int>(t->obs.size());
    }
    // One triangulation from every robot's observations, one linearization point (robot i's anchor, FEJ).
    std::optional<Eigen::Vector3d> p_f, lin;
    if (observations >= std::max(2, mo.min_observations)) p_f = triangulate(tracks, mo.triangulation);
    if (p_f) lin = mo.use_fej ? fej_feature_point(state, tr, *p_f) : p_f;
    Eigen::VectorXd r;
    Eigen::MatrixXd H_x, H_f;
    if (!lin || !feature_linear_system(state, tr, *p_f, *lin, mo.use_fej, r, H_x, H_f, 1)) {  // (20)
      ++st.common_rejected_triangulation;
      continue;
    }
    // (21) over the columns the feature touches (the rotations act on rows: the other columns stay zero).
    FeatureCi f;
    f.vars_i = touched_variables(state, tr);
    FeatureSplit own = split_feature_system(std::move(H_f), gather_columns(H_x, f.vars_i), std::move(r));
    std::vector<TopSystem> tops{{own.r_top, own.H_x_top, own.H_f_top}};
    bool ok = true;
    for (const auto& [l, t] : theirs) {  // (22), (23): the neighbours' tops
      if (!(ok = feature_linear_system(views[l], *t, *p_f, *lin, mo.use_fej, r, H_x, H_f, 1))) break;
      FeatureCi::Term term;
      term.reply = l;
      const auto in_view = touched_variables(views[l], *t);
      term.vars = touched_variables(views[l], *t, State::kImuSize);  // the same, in the reply's P
      tops.push_back(feature_top(H_f, gather_columns(H_x, in_view), r));  // (23): only its top enters (24)
      f.terms.push_back(std::move(term));
    }
    if (!ok) {
      ++st.common_rejected_triangulation;
      continue;
    }
    // The bottom of (21): robot i alone, into the EKF update with the independent features.
    if (own.r_bottom.size() > 0) {
      Eigen::MatrixXd S = own.H_x_bottom * sub_covariance(state.P, f.vars_i) * own.H_x_bottom.transpose();
      S.diagonal().array() += sigma2;
      if (below_threshold(own.r_bottom.dot(S.llt().solve(own.r_bottom)), own.r_bottom.size(), mo)) {
        ++st.bottom_used;
        Eigen::MatrixXd H_full = Eigen::MatrixXd::Zero(own.r_bottom.size(), state.size());
        for (int c = 0, v = 0; v < static_cast<int>(f.vars_i.size()); c += f.vars_i[v].size, ++v)
          H_full.middleCols(f.vars_i[v].offset, f.vars_i[v].size) = own.H_x_bottom.middleCols(c, f.vars_i[v].size);
        push_rows(std::move(H_full), std::move(own.r_bottom));
      } else {
        ++st.bottom_rejected_chi2;
      }
    }
    ProjectedCommonSystem proj = stack_and_project(tops);  // (24), (25)
    if (proj.r.size() == 0) {
      ++st.common_no_rows;
      continue;
    }
    f.r = std::move(proj.r);
    f.H_i = std::move(proj.H[0]);
    for (std::size_t k = 0; k < f.terms.size(); ++k) f.terms[k].H = std::move(proj.H[k + 1]);
    features.push_back(std::move(f));
  }

  st.ms_common = ms_since(t0);  // (includes the independent rows of common features without a reply)
  t0 = Clock::now();
  // One EKF update (19) of the independent features and the bottoms of (21).
  Eigen::VectorXd applied = Eigen::VectorXd::Zero(state.size());  // Δx_i since the linearization
  st.ekf_rows = rows;
  if (rows > 0) {
    Eigen::MatrixXd H(rows, state.size());
    Eigen::VectorXd r(rows);
    int row = 0;
    for (std::size_t k = 0; k < Hs.size(); ++k) {
      H.middleRows(row, Hs[k].rows()) = Hs[k];
      r.segment(row, rs[k].size()) = rs[k];
      row += static_cast<int>(rs[k].size());
    }
    compress_measurements(H, r);
    applied += ekf_update(state, H, r, sigma2);
  }
  st.ms_ekf = ms_since(t0);
  t0 = Clock::now();
  struct AddTime {  // the CI part's time, however it returns
    double& ms;
    Clock::time_point t0;
    ~AddTime() { ms += ms_since(t0); }
  } ci_time{st.ms_ci, t0};

  // A feature's (25) as a CI system: its residual corrected by −H̄'_i,x Δx_i, each neighbour's block of its reply.
  const auto feature_system = [&](const FeatureCi& f) {
    CiSystem sys;
    sys.vars_i = f.vars_i;
    sys.H_i = f.H_i;
    sys.r = f.r - f.H_i * gather_entries(applied, f.vars_i);
    for (const auto& t : f.terms) sys.neighbours.push_back({t.H, sub_covariance(replies[t.reply].P, t.vars)});
    sys.R = sigma2 * Eigen::MatrixXd::Identity(sys.r.size(), sys.r.size());
    return sys;
  };
  const auto apply = [&](const CiUpdate& u, const CiSystem& sys) {
    state.P = u.P_i;
    state.boxplus(u.dx_i);
    applied += u.dx_i;
    ++st.ci_updates;
    st.ci_rows += static_cast<int>(sys.r.size());
    st.neighbour_terms += static_cast<int>(sys.neighbours.size());
    st.omega_i_sum += u.weights.omega_i;
  };

  if (options_.schedule == CiSchedule::kPerFeature) {
    // (26)-(29) for one common feature after the other.
    for (const auto& f : features) {
      const CiSystem sys = feature_system(f);
      CiUpdate u;
      try {
        u = ci_update(state.P, sys, ci_weights(state.P, sys, options_.ci));
      } catch (const std::runtime_error&) {
        ++st.common_failed;
        continue;
      }
      if (!below_threshold(u.mahalanobis2, sys.r.size(), mo)) {
        ++st.common_rejected_chi2;
        continue;
      }
      apply(u, sys);
      ++st.common_used;
    }
    return st;
  }

  // kPerImage: every common feature's (25) stacked into one system over robot i's whole state and, per neighbour,
  // its whole reply; one set of weights over the neighbours that appear; each feature gated with its own rows of S.
  if (features.empty()) return st;
  // reply_of: the reply of each neighbour of the system, in order.
  const auto stacked = [&](const std::vector<const FeatureCi*>& list, std::vector<Eigen::Index>& first_row,
                           std::vector<std::size_t>& reply_of) {
    CiSystem sys;
    Eigen::Index m = 0;
    std::vector<char> used(replies.size(), 0);
    for (const FeatureCi* f : list) {
      first_row.push_back(m);
      m += f->r.size();
      for (const auto& t : f->terms) used[t.reply] = 1;
    }
    std::vector<int> slot(replies.size(), -1);
    for (std::size_t l = 0; l < replies.size(); ++l) {
      if (!used[l]) continue;
      slot[l] = static_cast<int>(sys.neighbours.size());
      sys.neighbours.push_back({Eigen::MatrixXd::Zero(m, replies[l].P.rows()), replies[l].P});
      reply_of.push_back(l);
    }
    // Robot i's columns: the union of the features' variables, in state order.
    std::map<int, int> sizes;  // variable offset -> size
    for (const FeatureCi* f : list)
      for (const auto& v : f->vars_i) sizes.emplace(v.offset, v.size);
    std::map<int, int> column;  // variable offset -> its first column in H_i
    int d = 0;
    for (const auto& [offset, size] : sizes) {
      sys.vars_i.push_back({offset, size});
      column[offset] = d;
      d += size;
    }
    sys.H_i = Eigen::MatrixXd::Zero(m, d);
    sys.r.resize(m);
    for (std::size_t k = 0; k < list.size(); ++k) {
      const FeatureCi& f = *list[k];
      const Eigen::Index row = first_row[k], rk = f.r.size();
      sys.r.segment(row, rk) = f.r - f.H_i * gather_entries(applied, f.vars_i);
      for (int c = 0, v = 0; v < static_cast<int>(f.vars_i.size()); c += f.vars_i[v].size, ++v)
        sys.H_i.block(row, column.at(f.vars_i[v].offset), rk, f.vars_i[v].size) = f.H_i.middleCols(c, f.vars_i[v].size);
      for (const auto& t : f.terms) {
        auto& H = sys.neighbours[static_cast<std::size_t>(slot[t.reply])].H;
        for (int c = 0, v = 0; v < static_cast<int>(t.vars.size()); c += t.vars[v].size, ++v)
          H.block(row, t.vars[v].offset, rk, t.vars[v].size) = t.H.middleCols(c, t.vars[v].size);
      }
    }
    sys.R = sigma2 * Eigen::MatrixXd::Identity(m, m);
    return sys;
  };
  std::vector<const FeatureCi*> all;
  for (const auto& f : features) all.push_back(&f);
  std::vector<Eigen::Index> first_row;
  std::vector<std::size_t> reply_of;
  const CiSystem everything = stacked(all, first_row, reply_of);
  check_system(state.P, everything);
  const CiWeights w = ci_weights(state.P, everything, options_.ci);
  check_weights(everything, w);
  // The weight-free products of (29) once: the gate below and the update of the features that pass it both take
  // their S from them (a subset of the rows, perhaps other weights), with no second product.
  const CiTerms terms = ci_terms(state.P, everything);
  const Eigen::MatrixXd S = ci_innovation_covariance(terms, {}, each_term(terms.A_j.size()), everything.R, w);
  // The gate of each feature: its rows of r' and of S (29) with these weights.
  std::vector<const FeatureCi*> passed;
  std::vector<Eigen::Index> passed_rows;
  for (std::size_t k = 0; k < all.size(); ++k) {
    const Eigen::Index row = first_row[k], rk = all[k]->r.size();
    const Eigen::VectorXd r_k = everything.r.segment(row, rk);
    const Eigen::LLT<Eigen::MatrixXd> llt(S.block(row, row, rk, rk));
    if (llt.info() == Eigen::Success && below_threshold(r_k.dot(llt.solve(r_k)), rk, mo)) {
      passed.push_back(all[k]);
      for (Eigen::Index i = 0; i < rk; ++i) passed_rows.push_back(row + i);
    } else {
      ++st.common_rejected_chi2;
    }
  }
  if (passed.empty()) return st;
  CiUpdate u;
  try {
    if (passed.size() == all.size()) {
      u = ci_finish(state.P, terms.PHt, S, everything.r, w);
      apply(u, everything);
    } else {
      // The system of the features that remain: its rows of the terms, the weights of the neighbours that remain
      // (fixed ones recomputed for them, optimal ones searched again).
      first_row.clear();
      std::vector<std::size_t> passed_reply_of;
      const CiSystem sys = stacked(passed, first_row, passed_reply_of);
      const CiWeights w_passed = ci_weights(state.P, sys, options_.ci);
      check_weights(sys, w_passed);
      std::vector<std::size_t> terms_of;
      for (std::size_t l : passed_reply_of)
        terms_of.push_back(static_cast<std::size_t>(std::find(reply_of.begin(), reply_of.end(), l) - reply_of.begin()));
      u = ci_finish(state.P, terms.PHt(Eigen::all, passed_rows),
                    ci_innovation_covariance(terms, passed_rows, terms_of, sys.R, w_passed), sys.r, w_passed);
      apply(u, sys);
    }
  } catch (const std::runtime_error&) {
    st.common_failed += static_cast<int>(passed.size());
    return st;
  }
  st.common_used += static_cast<int>(passed.size());
  return st;
}

}  // namespace coopnav::vio
