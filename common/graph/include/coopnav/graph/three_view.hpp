// The three-view multi-robot measurement of Indelman et al. (IJRR 2012), Appendix C: three images of a static
// scene, taken by one robot or several, at three times t_1 < t_2 < t_3 (not necessarily known in advance), give
// the constraints (79) on the translations T_12 = P_2 - P_1 and T_23 = P_3 - P_2 and the line-of-sight vectors q_i
// of the matched features, all in NED:
//   (79a) q_1 . (T_12 x q_2) = 0,  (79b) q_2 . (T_23 x q_3) = 0,
//   (79c) (q_2 x q_1) . (q_3 x T_23) = (q_1 x T_12) . (q_3 x q_2).
// Stacked over the features seen in all three views (N_123, rows U, W), in views 2 and 3 (N_23, rows F) and in
// views 1 and 2 (N_12, rows G), (80)-(86), the residual (87) is
//   z = [U; F; 0] T_23 - [W; 0; G] T_12,  f = q_2 x q_3 (83), g = q_1 x q_2 (84), u^T = g^T [q_3]x (85),
//   w^T = f^T [q_1]x (86),
// rows in that order: N_123 rows u^T T_23 - w^T T_12, then N_23 rows f^T T_23, then N_12 rows -g^T T_12.
// z = 0 for exact navigation and imagery; linearized about the estimates (88)-(89):
//   z ~ H_3 X_3(t_3) + H_2 X_2(t_2) + H_1 X_1(t_1) + D v,
// X_i the 15-state navigation errors of inertial.hpp (only dP and dPsi enter), v the pixel noise of every matched
// feature in every view it is in.
//
// Camera: a pinhole (fx, fy, cx, cy; x right, y down, z along the optical axis) rigidly mounted with C_Body^Cam; the
// line of sight of a pixel (u, v) is q^c = [(u - cx)/fx, (v - cy)/fy, 1] (not normalized: (87) is homogeneous in each
// q, and D is taken with the same q), q = C_NED^Body C_Body^Cam q^c. The camera sits at the navigation origin.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <optional>
#include <vector>

#include "coopnav/graph/inertial.hpp"

namespace coopnav::graph {

struct PinholeCamera {
  double fx = 500.0, fy = 500.0, cx = 320.0, cy = 240.0;
  int width = 640, height = 480;
  Eigen::Matrix3d C_body_cam = Eigen::Matrix3d::Identity();  ///< camera axes to body axes
  /// q^c of a pixel.
  Eigen::Vector3d line_of_sight(const Eigen::Vector2d& uv) const;
  /// d q^c / d (u, v).
  Eigen::Matrix<double, 3, 2> d_line_of_sight_d_pixel() const;
  /// The pixel of a NED point seen from `nav` (position and attitude), if in front of the camera and in the image.
  std::optional<Eigen::Vector2d> project(const NavState& nav, const Eigen::Vector3d& point_ned) const;
};

/// Matched features of three views: pixels in each view they are in.
struct ThreeViewFeatures {
  std::vector<std::array<Eigen::Vector2d, 3>> in_all;     ///< N_123: pixels in views 1, 2, 3
  std::vector<std::array<Eigen::Vector2d, 2>> in_23;      ///< N_23: pixels in views 2, 3
  std::vector<std::array<Eigen::Vector2d, 2>> in_12;      ///< N_12: pixels in views 1, 2
  int rows() const { return static_cast<int>(in_all.size() + in_23.size() + in_12.size()); }
  /// Pixel noise elements: 6 per N_123 feature, 4 per pair, in the order of the rows (u, v per view, views ascending).
  int noise_size() const { return static_cast<int>(6 * in_all.size() + 4 * (in_23.size() + in_12.size())); }
};

struct ThreeViewLinearization {
  Eigen::VectorXd z;                  ///< (87) at the estimates and the measured pixels
  std::array<Eigen::MatrixXd, 3> H;   ///< (89) H_1, H_2, H_3: rows x 15
  Eigen::MatrixXd D;                  ///< (89) rows x noise_size()
};

/// (87) and its linearization (89) at the navigation solutions of the three views (view 1 first).
ThreeViewLinearization linearize_three_view(const std::array<NavState, 3>& views, const PinholeCamera& camera,
                                            const ThreeViewFeatures& features);

}  // namespace coopnav::graph
