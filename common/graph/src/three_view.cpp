#include "coopnav/graph/three_view.hpp"

namespace coopnav::graph {

namespace {

using Eigen::Vector3d;
using Row3 = Eigen::RowVector3d;

/// One row of (87) with its gradients with respect to the NED lines of sight and the two translations.
struct RowGradient {
  double z = 0.0;
  Row3 dq[3] = {Row3::Zero(), Row3::Zero(), Row3::Zero()};
  Row3 dT12 = Row3::Zero(), dT23 = Row3::Zero();
};

// u^T T_23 - w^T T_12 = (q1 x q2).(q3 x T23) - (q2 x q3).(q1 x T12), with a = q3 x T23, b = q1 x T12.
RowGradient triple_row(const Vector3d& q1, const Vector3d& q2, const Vector3d& q3, const Vector3d& T12,
                       const Vector3d& T23) {
  const Vector3d g = q1.cross(q2), f = q2.cross(q3), a = q3.cross(T23), b = q1.cross(T12);
  RowGradient r;
  r.z = g.dot(a) - f.dot(b);
  r.dq[0] = (q2.cross(a) - T12.cross(f)).transpose();
  r.dq[1] = (a.cross(q1) - q3.cross(b)).transpose();
  r.dq[2] = (T23.cross(g) - b.cross(q2)).transpose();
  r.dT23 = g.cross(q3).transpose();  // u = g x q3: u^T = g^T [q3]x (85)
  r.dT12 = -f.cross(q1).transpose();  // w = f x q1 (86)
  return r;
}

}  // namespace

Eigen::Vector3d PinholeCamera::line_of_sight(const Eigen::Vector2d& uv) const {
  return {(uv.x() - cx) / fx, (uv.y() - cy) / fy, 1.0};
}

Eigen::Matrix<double, 3, 2> PinholeCamera::d_line_of_sight_d_pixel() const {
  Eigen::Matrix<double, 3, 2> J = Eigen::Matrix<double, 3, 2>::Zero();
  J(0, 0) = 1.0 / fx;
  J(1, 1) = 1.0 / fy;
  return J;
}

std::optional<Eigen::Vector2d> PinholeCamera::project(const NavState& nav, const Eigen::Vector3d& point) const {
  const Eigen::Matrix3d C_ned_cam = dcm_body_to_ned(nav.euler) * C_body_cam;
  const Vector3d pc = C_ned_cam.transpose() * (point - nav.p);
  if (pc.z() <= 1e-6) return std::nullopt;
  const Eigen::Vector2d uv(fx * pc.x() / pc.z() + cx, fy * pc.y() / pc.z() + cy);
  if (uv.x() < 0 || uv.y() < 0 || uv.x() > width || uv.y() > height) return std::nullopt;
  return uv;
}

ThreeViewLinearization linearize_three_view(const std::array<NavState, 3>& views, const PinholeCamera& cam,
                                            const ThreeViewFeatures& features) {
  using I = ErrorIndex;
  std::array<Eigen::Matrix3d, 3> C;  // camera to NED of each view
  for (int i = 0; i < 3; ++i) C[i] = dcm_body_to_ned(views[i].euler) * cam.C_body_cam;
  const Vector3d T12 = views[1].p - views[0].p, T23 = views[2].p - views[1].p;
  const int n = features.rows();
  ThreeViewLinearization out;
  out.z.setZero(n);
  for (auto& H : out.H) H.setZero(n, ErrorIndex::kDim);
  out.D.setZero(n, features.noise_size());
  const Eigen::Matrix<double, 3, 2> dqc = cam.d_line_of_sight_d_pixel();

  int row = 0, col = 0;
  // A row's gradients into H and D: dP enters through T12 = P2 - P1, T23 = P3 - P2 with the sign of P_est
  // (dP = P_est - P_true); dPsi through q_est = q_true + [q]x dPsi (inertial.hpp); v through q = C q^c(u, v).
  const auto los = [&](int view, const Eigen::Vector2d& uv) -> Vector3d { return C[view] * cam.line_of_sight(uv); };
  const auto add_view = [&](const RowGradient& g, int view, const Vector3d& q) {
    out.H[view].block<1, 3>(row, I::kPsi) += g.dq[view] * skew(q);
    out.D.block<1, 2>(row, col) = g.dq[view] * C[view] * dqc;
    col += 2;
  };
  const auto add_translations = [&](const RowGradient& g) {
    out.z(row) = g.z;
    out.H[0].block<1, 3>(row, I::kP) += -g.dT12;
    out.H[1].block<1, 3>(row, I::kP) += g.dT12 - g.dT23;
    out.H[2].block<1, 3>(row, I::kP) += g.dT23;
  };

  for (const auto& px : features.in_all) {
    const Vector3d q1 = los(0, px[0]), q2 = los(1, px[1]), q3 = los(2, px[2]);
    const RowGradient g = triple_row(q1, q2, q3, T12, T23);
    add_translations(g);
    add_view(g, 0, q1);
    add_view(g, 1, q2);
    add_view(g, 2, q3);
    ++row;
  }
  for (const auto& px : features.in_23) {  // f^T T23 = q2 . (q3 x T23)
    const Vector3d q2 = los(1, px[0]), q3 = los(2, px[1]);
    RowGradient g;
    g.z = q2.cross(q3).dot(T23);
    g.dq[1] = q3.cross(T23).transpose();
    g.dq[2] = T23.cross(q2).transpose();
    g.dT23 = q2.cross(q3).transpose();
    add_translations(g);
    add_view(g, 1, q2);
    add_view(g, 2, q3);
    ++row;
  }
  for (const auto& px : features.in_12) {  // -g^T T12 = -q1 . (q2 x T12)
    const Vector3d q1 = los(0, px[0]), q2 = los(1, px[1]);
    RowGradient g;
    g.z = -q1.cross(q2).dot(T12);
    g.dq[0] = -q2.cross(T12).transpose();
    g.dq[1] = -T12.cross(q1).transpose();
    g.dT12 = -q1.cross(q2).transpose();
    add_translations(g);
    add_view(g, 0, q1);
    add_view(g, 1, q2);
    ++row;
  }
  return out;
}

}  // namespace coopnav::graph
