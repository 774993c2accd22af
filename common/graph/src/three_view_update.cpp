#include "coopnav/graph/three_view_update.hpp"

#include <algorithm>
#include <stdexcept>

#include <Eigen/Geometry>

namespace coopnav::graph {

namespace {

using Eigen::Matrix3d;
using Eigen::MatrixXd;
using Eigen::Vector3d;
using Eigen::VectorXd;
using I = ErrorIndex;

// Calls f(features of one feature alone, its pixel-noise columns) for every feature, in the rows' order of (87):
// N_123 (6 noise columns each), then N_23 and N_12 (4 each).
template <class F>
void for_each_single_feature(const ThreeViewFeatures& features, F&& f) {
  for (const auto& px : features.in_all) {
    ThreeViewFeatures single;
    single.in_all.push_back(px);
    f(single, 6);
  }
  for (const auto& px : features.in_23) {
    ThreeViewFeatures single;
    single.in_23.push_back(px);
    f(single, 4);
  }
  for (const auto& px : features.in_12) {
    ThreeViewFeatures single;
    single.in_12.push_back(px);
    f(single, 4);
  }
}

/// The columns of linearize_three_view's D that belong to the pixels of view `view` (0, 1, 2), in its order.
std::vector<int> noise_columns(const ThreeViewFeatures& f, int view) {
  std::vector<int> cols;
  int c = 0;
  for (std::size_t k = 0; k < f.in_all.size(); ++k, c += 6) {
    cols.push_back(c + 2 * view);
    cols.push_back(c + 2 * view + 1);
  }
  for (std::size_t k = 0; k < f.in_23.size(); ++k, c += 4) {
    if (view == 0) continue;
    cols.push_back(c + 2 * (view - 1));
    cols.push_back(c + 2 * (view - 1) + 1);
  }
  for (std::size_t k = 0; k < f.in_12.size(); ++k, c += 4) {
    if (view == 2) continue;
    cols.push_back(c + 2 * view);
    cols.push_back(c + 2 * view + 1);
  }
  return cols;
}

/// Adds h to pixel coordinate j of the features, in the order of linearize_three_view's noise (D's columns).
void perturb_pixel(ThreeViewFeatures& f, int j, double h) {
  const int n_all = 6 * static_cast<int>(f.in_all.size()), n_23 = 4 * static_cast<int>(f.in_23.size());
  if (j < n_all) {
    f.in_all[static_cast<std::size_t>(j / 6)][static_cast<std::size_t>((j % 6) / 2)](j % 2) += h;
  } else if (j < n_all + n_23) {
    j -= n_all;
    f.in_23[static_cast<std::size_t>(j / 4)][static_cast<std::size_t>((j % 4) / 2)](j % 2) += h;
  } else {
    j -= n_all + n_23;
    f.in_12[static_cast<std::size_t>(j / 4)][static_cast<std::size_t>((j % 4) / 2)](j % 2) += h;
  }
}

MatrixXd select_columns(const MatrixXd& D, const std::vector<int>& cols) {
  MatrixXd out(D.rows(), static_cast<Eigen::Index>(cols.size()));
  for (std::size_t k = 0; k < cols.size(); ++k) out.col(static_cast<Eigen::Index>(k)) = D.col(cols[k]);
  return out;
}


}  // namespace

NavState corrected_solution(const NavState& prior, const Vector15d& dX) {
  NavState e = prior;
  e.p -= dX.segment<3>(I::kP);
  e.v -= dX.segment<3>(I::kV);
  e.euler = euler_of(so3_exp(dX.segment<3>(I::kPsi)) * dcm_body_to_ned(e.euler));
  e.drift += dX.segment<3>(I::kD);
  e.bias += dX.segment<3>(I::kB);
  return e;
}

/// The errors-in-variables mean E[K(v) z(v)] / sigma^2 of the smoother's correction, to second order in the pixel
/// noise, with the derivation of three_view_update (there for robot q's gain (76)-(78)) applied to the gain
/// of the augmented state: per pixel coordinate j of the feature of row r, c = sum_i P_{X,i} dh_i^T,
/// y = sum_{i,j} dh_i P_ij H_j^T + sigma^2 dd D^T (every pair: the smoother knows every cross-covariance),
/// dK D_j = (c - K y^T) w_r - K_r (y w), w = P_z^-1 D_j. Returns sigma^2 times the sum (the whole augmented state).
Eigen::VectorXd smoother_bias_mean(const MatrixXd& P, const std::array<int, 3>& blk, const std::array<NavState, 3>& at,
                                   const PinholeCamera& camera, const ThreeViewFeatures& features, double s2) {
  const ThreeViewLinearization base = linearize_three_view(at, camera, features);
  const Eigen::Index m = base.z.size(), n = P.rows();
  MatrixXd PHt = MatrixXd::Zero(n, m);
  for (std::size_t v = 0; v < 3; ++v) PHt += P.middleCols(15 * blk[v], 15) * base.H[v].transpose();
  MatrixXd Pz = s2 * base.D * base.D.transpose();
  for (std::size_t v = 0; v < 3; ++v) Pz += base.H[v] * PHt.middleRows(15 * blk[v], 15);
  const Eigen::LDLT<MatrixXd> ldlt(Pz);
  const MatrixXd K = ldlt.solve(PHt.transpose()).transpose();
  const MatrixXd W = ldlt.solve(base.D);
  const double h = 1e-4;
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(n);
  int row = 0, col = 0;
  const auto one_feature = [&](const ThreeViewFeatures& single, int ncols) {
    const ThreeViewLinearization l0 = linearize_three_view(at, camera, single);
    for (int k = 0; k < ncols; ++k) {
      ThreeViewFeatures fk = single;
      perturb_pixel(fk, k, h);
      const ThreeViewLinearization l1 = linearize_three_view(at, camera, fk);
      std::array<Eigen::RowVectorXd, 3> dh;
      for (std::size_t v = 0; v < 3; ++v) dh[v] = (l1.H[v].row(0) - l0.H[v].row(0)) / h;
      const Eigen::RowVectorXd dd = (l1.D.row(0) - l0.D.row(0)) / h;
      Eigen::VectorXd c = Eigen::VectorXd::Zero(n);
      Eigen::RowVectorXd y = s2 * dd * base.D.middleCols(col, ncols).transpose();
      for (std::size_t v = 0; v < 3; ++v) {
        c += P.middleCols(15 * blk[v], 15) * dh[v].transpose();
        y += dh[v] * PHt.middleRows(15 * blk[v], 15);
      }
      const Eigen::VectorXd w = W.col(col + k);
      mean += (c - K * y.transpose()) * w(row) - K.col(row) * y.dot(w);
    }
    ++row;
    col += ncols;
  };
  for_each_single_feature(features, one_feature);
  return s2 * mean;
}


ThreeViewUpdate three_view_update(const std::array<NodeId, 3>& nodes, const std::vector<MatrixXd>& P,
                                  const std::vector<std::vector<MatrixXd>>& cross, const std::array<NavState, 2>& partner,
                                  const NavState& prior, const ThreeViewFeatures& features,
                                  const ThreeViewUpdateOptions& cfg, const ThreeViewTruth* truth) {
  if (cfg.linear_measurement >= 2 && !truth)
    throw std::invalid_argument("three_view_update: linear_measurement diagnostics need the truth of the views");
  const std::array<int, 3> view{2, 0, 1};  // inputs q, partner t1, partner t2 are views 3, 1, 2
  const auto corrected = [&prior](const Vector15d& dX) { return corrected_solution(prior, dX); };
  const std::array<NavState, 3> robot_I_views{partner[0], partner[1], NavState{}};
  const ThreeViewFeatures& clean = cfg.linear_measurement >= 3 ? truth->clean : features;
  ThreeViewUpdate rec;
  struct Linearized {
    ThreeViewLinearization lin;
    std::vector<UpdateInput> inputs;
    MatrixXd K;
  };
  const auto linearize = [&](const ThreeViewFeatures& f, const NavState& ii) {
    std::array<NavState, 3> at = robot_I_views;
    at[2] = ii;
    if (cfg.linear_measurement >= 2) at = truth->views;
    Linearized out;
    out.lin = linearize_three_view(at, cfg.camera, cfg.linear_measurement >= 3 ? clean : f);
    out.inputs.resize(3);
    for (std::size_t i = 0; i < 3; ++i) {
      const MatrixXd D = select_columns(out.lin.D, noise_columns(f, view[i]));
      out.inputs[i] = {nodes[i], out.lin.H[static_cast<std::size_t>(view[i])], D,
                       cfg.pixel_sigma * cfg.pixel_sigma * MatrixXd::Identity(D.cols(), D.cols())};
    }
    out.K = partial_update_gain(0, out.inputs, P, cross);
    if (cfg.linear_measurement >= 2) {
      // Diagnostics: z replaced by (89) at the true errors of the three solutions, plus the pixel noise's own
      // effect on (87) at the true poses.
      out.lin.z = linearize_three_view(truth->views, cfg.camera, f).z;
      const std::array<const NavState*, 3> est{&robot_I_views[0], &robot_I_views[1], &prior};
      for (std::size_t i = 0; i < 3; ++i) {
        const auto v = static_cast<std::size_t>(view[i]);
        out.lin.z += out.inputs[i].H * error_state(*est[v], truth->views[v]);
      }
    }
    return out;
  };
  // Iteration j (iterated EKF, Gauss-Newton on robot II's state only; iterations = 1 is the plain EKF): with
  // robot II at prior - dX_j, z_j ~ H_q (X_q - dX_j) + sum_i H_i X_i + D v, so the measurement of the prior's
  // error is z_j + H_q dX_j and dX_{j+1} = K_j (z_j + H_q dX_j).
  Linearized L;
  Eigen::VectorXd z;
  Vector15d dX = Vector15d::Zero();
  for (int it = 0; it < std::max(1, cfg.iterations); ++it) {
    L = linearize(features, corrected(dX));
    z = L.lin.z + (cfg.linear_measurement >= 2 ? Eigen::VectorXd::Zero(L.lin.z.size()) : Eigen::VectorXd(L.inputs[0].H * dX));
    const Vector15d next = L.K * z;
    const double step = (next - dX).cwiseQuotient(P[0].diagonal().cwiseSqrt()).cwiseAbs().maxCoeff();
    dX = next;
    rec.iterations = it + 1;
    if (step < 1e-6) break;
  }
  if (cfg.bias_compensation && cfg.linear_measurement != 3) {
    // The gain is built from the measured lines of sight, so K(v) is correlated with the noise D v in z (errors
    // in variables): the correction K z has the mean E[K(v) z(v)] ~ sigma^2 sum_j (dK/dv_j) D_j to second order
    // in the pixel noise, the sum over every pixel coordinate j. Subtract that estimate (at robot II's corrected
    // solution). A pixel of the feature of row r changes only row r of the H_i and D, so with K = P_qz P_z^-1
    // (76)-(78), dP_qz = c e_r^T, c = sum_i P_qi dh_i^T, and dP_z = e_r y + y^T e_r^T,
    // y = sum_{(i,j) in (78)} dh_i P_ij H_j^T + sigma^2 dd D^T:
    //   dK D_j = (c - K y^T) w_r - K_r (y w),  w = P_z^-1 D_j.
    const std::array<NavState, 3> at = cfg.linear_measurement >= 2
                                            ? truth->views
                                            : std::array<NavState, 3>{robot_I_views[0], robot_I_views[1], corrected(dX)};
    const Linearized base = linearize(features, at[2]);
    const auto C = [&](std::size_t i, std::size_t j) -> const MatrixXd& { return i == j ? P[i] : cross[i][j]; };
    const Eigen::Index m = base.lin.z.size();
    MatrixXd Pz = MatrixXd::Zero(m, m);
    for (std::size_t i = 0; i < 3; ++i) {
      Pz += base.inputs[i].D * base.inputs[i].R * base.inputs[i].D.transpose();
      for (std::size_t j = 0; j < 3; ++j)
        if ((i == 0) == (j == 0)) Pz += base.inputs[i].H * C(i, j) * base.inputs[j].H.transpose();
    }
    const MatrixXd W = Pz.ldlt().solve(base.lin.D);  // P_z^-1 D_j for every column j
    const double s2 = cfg.pixel_sigma * cfg.pixel_sigma, h = 1e-4;
    Vector15d mean = Vector15d::Zero();
    int row = 0, col = 0;
    const auto one_feature = [&](ThreeViewFeatures single, int ncols) {
      const ThreeViewLinearization l0 = linearize_three_view(at, cfg.camera, single);
      for (int k = 0; k < ncols; ++k) {
        ThreeViewFeatures fk = single;
        perturb_pixel(fk, k, h);
        const ThreeViewLinearization l1 = linearize_three_view(at, cfg.camera, fk);
        std::array<Eigen::RowVectorXd, 3> dh;  // d(row r of H of input i)/dv, inputs ordered as `view`
        for (std::size_t i = 0; i < 3; ++i) {
          const auto v = static_cast<std::size_t>(view[i]);
          dh[i] = (l1.H[v].row(0) - l0.H[v].row(0)) / h;
        }
        const Eigen::RowVectorXd dd = (l1.D.row(0) - l0.D.row(0)) / h;  // this feature's own columns
        Vector15d c = Vector15d::Zero();
        for (std::size_t i = 0; i < 3; ++i) c += C(0, i) * dh[i].transpose();
        Eigen::RowVectorXd y = s2 * dd * base.lin.D.middleCols(col, ncols).transpose();
        for (std::size_t i = 0; i < 3; ++i)
          for (std::size_t j = 0; j < 3; ++j)
            if ((i == 0) == (j == 0)) y += dh[i] * C(i, j) * base.inputs[j].H.transpose();
        const Eigen::VectorXd w = W.col(col + k);
        mean += (c - base.K * y.transpose()) * w(row) - base.K.col(row) * y.dot(w);
      }
      ++row;
      col += ncols;
    };
    for_each_single_feature(features, one_feature);
    rec.bias_compensation = s2 * mean;
    dX -= rec.bias_compensation;
  }
  rec.inputs = L.inputs;
  rec.K = L.K;
  rec.z = z;
  // The innovation's own statistics (for the record): P_z with every cross term the caller believes in.
  MatrixXd Pz = MatrixXd::Zero(z.size(), z.size());
  for (std::size_t i = 0; i < 3; ++i) {
    Pz += rec.inputs[i].D * rec.inputs[i].R * rec.inputs[i].D.transpose();
    for (std::size_t j = 0; j < 3; ++j) Pz += rec.inputs[i].H * (i == j ? P[i] : cross[i][j]) * rec.inputs[j].H.transpose();
  }
  rec.innovation_nis = z.dot(Pz.ldlt().solve(z));
  rec.correction = dX;
  return rec;
}

}  // namespace coopnav::graph
