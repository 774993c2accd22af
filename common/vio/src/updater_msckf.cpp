#include "coopnav/vio/updater_msckf.hpp"

#include <Eigen/Jacobi>
#include <map>
#include <mutex>

#include "coopnav/stats/chi_square.hpp"
#include "coopnav/vio/camera_model.hpp"
#include "coopnav/vio/state_helper.hpp"

namespace coopnav::vio {

double chi2_threshold(int dof, double confidence) {
  static std::mutex mutex;
  static std::map<std::pair<int, double>, double> cache;
  std::lock_guard<std::mutex> lock(mutex);
  const auto key = std::make_pair(dof, confidence);
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  const double v = stats::chi2_quantile(confidence, dof);
  cache[key] = v;
  return v;
}

std::optional<Eigen::Vector3d> fej_feature_point(const State& state, const FeatureTrack& track,
                                                 const Eigen::Vector3d& p_G_f) {
  for (const auto& o : track.obs) {
    const int k = state.find_clone(o.t_cam);
    if (k < 0) continue;
    // Its position relative to the anchor (first observing clone) from the current estimates, placed with the
    // anchor's first estimate, so that clones and feature are linearized at one consistent configuration (keeps
    // the yaw / translation nullspace of (17), cf. OpenVINS' anchored FEJ).
    const Clone& a = state.clones[k];
    const Eigen::Vector3d p_A_f = jpl_to_rot(a.q_I_G) * (p_G_f - a.p_G_I);
    return Eigen::Vector3d(jpl_to_rot(a.q_I_G_fej).transpose() * p_A_f + a.p_G_I_fej);
  }
  return std::nullopt;
}

bool feature_linear_system(const State& state, const FeatureTrack& track, const Eigen::Vector3d& p_G_f, bool use_fej,
                           Eigen::VectorXd& r, Eigen::MatrixXd& H_x, Eigen::MatrixXd& H_f) {
  const auto lin = use_fej ? fej_feature_point(state, track, p_G_f) : std::optional<Eigen::Vector3d>(p_G_f);
  if (!lin) return false;
  return feature_linear_system(state, track, p_G_f, *lin, use_fej, r, H_x, H_f);
}

bool feature_linear_system(const State& state, const FeatureTrack& track, const Eigen::Vector3d& p_G_f,
                           const Eigen::Vector3d& p_G_f_lin, bool use_fej, Eigen::VectorXd& r, Eigen::MatrixXd& H_x,
                           Eigen::MatrixXd& H_f, int min_observations) {
  std::vector<std::pair<int, const TrackObservation*>> used;
  for (const auto& o : track.obs) {
    const int k = state.find_clone(o.t_cam);
    if (k >= 0) used.emplace_back(k, &o);
  }
  if (static_cast<int>(used.size()) < min_observations) return false;
  const int m = static_cast<int>(used.size());
  const int n = state.size();
  r.setZero(2 * m);
  H_x.setZero(2 * m, n);
  H_f.setZero(2 * m, 3);
  for (int j = 0; j < m; ++j) {
    const int k = used[j].first;
    const TrackObservation& o = *used[j].second;
    const Clone& cl = state.clones[k];
    const CameraCalib& cal = state.cams[o.cam];
    double depth = 0.0;
    const Eigen::Vector2d z_hat = project(cl.q_I_G, cl.p_G_I, cal.q_C_I, cal.p_C_I, cal.model, cal.zeta, p_G_f,
                                          nullptr, &depth);
    if (depth <= 0.0) return false;
    ProjectionJacobians J;
    project(use_fej ? cl.q_I_G_fej : cl.q_I_G, use_fej ? cl.p_G_I_fej : cl.p_G_I, cal.q_C_I, cal.p_C_I, cal.model,
            cal.zeta, p_G_f_lin, &J);
    r.segment<2>(2 * j) = o.uv - z_hat;
    const int ic = state.clone_index(k);
    H_x.block<2, 3>(2 * j, ic) = J.d_z_d_theta_I;
    H_x.block<2, 3>(2 * j, ic + 3) = J.d_z_d_p_G_I;
    const int ie = state.extrinsics_index(o.cam);
    if (ie >= 0) {
      H_x.block<2, 3>(2 * j, ie) = J.d_z_d_theta_C_I;
      H_x.block<2, 3>(2 * j, ie + 3) = J.d_z_d_p_C_I;
    }
    const int iz = state.intrinsics_index(o.cam);
    if (iz >= 0) H_x.block<2, 8>(2 * j, iz) = J.d_z_d_zeta;
    H_f.block<2, 3>(2 * j, 0) = J.d_z_d_p_f;
  }
  return true;
}

void nullspace_project_givens(Eigen::MatrixXd& H_f, Eigen::MatrixXd& H_x, Eigen::VectorXd& r) {
  const Eigen::Index m = H_f.rows();
  for (Eigen::Index c = 0; c < H_f.cols(); ++c) {
    for (Eigen::Index i = m - 1; i > c; --i) {
      Eigen::JacobiRotation<double> G;
      G.makeGivens(H_f(i - 1, c), H_f(i, c));
      // G^* applied on rows (i-1, i) zeroes H_f(i, c).
      H_f.applyOnTheLeft(i - 1, i, G.adjoint());
      H_x.applyOnTheLeft(i - 1, i, G.adjoint());
      r.applyOnTheLeft(i - 1, i, G.adjoint());
    }
  }
  const Eigen::Index k = H_f.cols();
  H_x = H_x.bottomRows(m - k).eval();
  r = r.tail(m - k).eval();
}

void compress_measurements(Eigen::MatrixXd& H, Eigen::VectorXd& r) {
  if (H.rows() <= H.cols()) return;
  const Eigen::Index n = H.cols();
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(H);
  const Eigen::VectorXd qtr = qr.householderQ().adjoint() * r;
  H = qr.matrixQR().topRows(n).triangularView<Eigen::Upper>();
  r = qtr.head(n);
}

bool msckf_track_rows(const State& state, const FeatureTrack& tr, const MsckfOptions& o, MsckfStats& stats,
                      Eigen::VectorXd& r, Eigen::MatrixXd& H_x) {
  int m = 0;
  for (const auto& ob : tr.obs) m += state.find_clone(ob.t_cam) >= 0 ? 1 : 0;
  if (m < o.min_observations) return false;
  ++stats.features_in;
  auto p_f = triangulate(state, tr, o.triangulation);
  if (!p_f) {
    ZeroParallaxOptions zp = o.zero_parallax;
    zp.pixel_sigma = o.pixel_sigma;  // the test is against the measurement noise of the update
    p_f = zero_parallax_point(state, tr, zp);
    stats.zero_parallax += p_f ? 1 : 0;
  }
  if (!p_f) {
    ++stats.rejected_triangulation;
    return false;
  }
  Eigen::MatrixXd H_f;
  if (!feature_linear_system(state, tr, *p_f, o.use_fej, r, H_x, H_f)) {
    ++stats.rejected_triangulation;
    return false;
  }
  nullspace_project_givens(H_f, H_x, r);  // (18)
  // chi-square gate: r^T (H P H^T + sigma^2 I)^-1 r < chi2_dof(confidence)
  Eigen::MatrixXd S = H_x * state.P * H_x.transpose();
  S.diagonal().array() += o.pixel_sigma * o.pixel_sigma;
  const double d2 = r.dot(S.llt().solve(r));
  if (!(d2 < o.chi2_multiplier * chi2_threshold(static_cast<int>(r.size()), o.chi2_confidence))) {
    ++stats.rejected_chi2;
    return false;
  }
  stats.rows += static_cast<int>(r.size());
  ++stats.features_used;
  return true;
}

MsckfStats MsckfUpdater::update(State& state, const std::vector<FeatureTrack>& tracks) const {
  MsckfStats stats;
  const int n = state.size();
  const double sigma2 = options_.pixel_sigma * options_.pixel_sigma;
  std::vector<Eigen::MatrixXd> Hs;
  std::vector<Eigen::VectorXd> rs;
  int total_rows = 0;
  for (const auto& tr : tracks) {
    Eigen::VectorXd r;
    Eigen::MatrixXd H_x;
    if (!msckf_track_rows(state, tr, options_, stats, r, H_x)) continue;
    total_rows += static_cast<int>(r.size());
    Hs.push_back(std::move(H_x));
    rs.push_back(std::move(r));
  }
  if (total_rows == 0) return stats;
  Eigen::MatrixXd H(total_rows, n);
  Eigen::VectorXd r(total_rows);
  int row = 0;
  for (std::size_t i = 0; i < Hs.size(); ++i) {
    H.middleRows(row, Hs[i].rows()) = Hs[i];
    r.segment(row, rs[i].size()) = rs[i];
    row += static_cast<int>(rs[i].size());
  }
  compress_measurements(H, r);
  ekf_update(state, H, r, sigma2);
  return stats;
}

}  // namespace coopnav::vio
