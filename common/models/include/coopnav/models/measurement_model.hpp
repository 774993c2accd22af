// Exteroceptive measurement models.
// Kia et al. (001_7c1b5768da7c3949.txt), eq. (3): z_ab = h_ab(x^a, x^b) + nu^a, and eq. (6):
//   H~_a = -d h_ab / d x^a,   H~_b = +d h_ab / d x^b.
// Models here return the plain Jacobians d h / d x_a and d h / d x_b; the filters apply the signs of (6).
// Absolute measurements (absolute position, known landmark) depend on x_a only (H~_b = 0 in (6)).
#pragma once

#include <Eigen/Dense>
#include <memory>
#include <string>

namespace coopnav::models {

/// Every kind of exteroceptive measurement the Kia et al. study uses, plus the common planar sensors.
enum class MeasurementKind {
  RelativePose,      ///< pose of b in a's frame: (dx, dy, dphi), 3
  RelativePosition,  ///< position of b in a's frame: (dx, dy), 2
  Range,             ///< |p_b - p_a|, 1
  Bearing,           ///< angle of p_b in a's frame, 1
  RangeBearing,      ///< (range, bearing), 2
  AbsolutePosition,  ///< position of a in the world frame (GPS), 2
  KnownLandmark,     ///< (range, bearing) from a to a known landmark point, 2
};

const char* to_string(MeasurementKind kind);
/// Parses "relative_pose", "range_bearing", ...; throws std::invalid_argument naming the bad text.
MeasurementKind measurement_kind_from_string(const std::string& text);
/// True for kinds that involve a second robot b (the "landmark robot").
bool is_relative(MeasurementKind kind);

class MeasurementModel {
public:
  virtual ~MeasurementModel() = default;
  virtual MeasurementKind kind() const = 0;
  /// Size of z.
  virtual int dim() const = 0;
  /// h(x_a, x_b). x_b is ignored (may be null) for absolute kinds.
  /// Optional Jacobians d_h_d_xa (dim x n_a) and d_h_d_xb (dim x n_b; zero-sized for absolute kinds).
  virtual Eigen::VectorXd predict(const Eigen::VectorXd& x_a, const Eigen::VectorXd* x_b,
                                  Eigen::MatrixXd* d_h_d_xa = nullptr,
                                  Eigen::MatrixXd* d_h_d_xb = nullptr) const = 0;
  /// z - h with angle components wrapped to (-pi, pi].
  virtual Eigen::VectorXd residual(const Eigen::VectorXd& z, const Eigen::VectorXd& h) const = 0;
};

}  // namespace coopnav::models
