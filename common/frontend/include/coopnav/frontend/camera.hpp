// The camera of the front end: coopnav_vio's camera model (vio/camera_model.hpp: radtan or equidistant, zeta =
// [fx fy cx cy d0..d3]) with the image size, checked once, and the undistortion of many pixels at once.
#pragma once

#include <Eigen/Dense>
#include <vector>

#include "coopnav/vio/camera_model.hpp"

namespace coopnav::frontend {

struct Camera {
  vio::DistortionModel model = vio::DistortionModel::kRadTan;
  vio::Intrinsics zeta = vio::Intrinsics::Zero();
  int width = 0;
  int height = 0;

  /// Mean focal length (px): converts pixel thresholds into normalized-plane ones.
  double focal() const { return 0.5 * (zeta[0] + zeta[1]); }
};

/// The front end's camera of any calibration with model, zeta, width and height (vio::CameraCalib of the
/// simulator, datasets::EurocCameraCalib of a dataset).
template <class Calib>
Camera camera_of(const Calib& c) {
  Camera cam;
  cam.model = c.model;
  cam.zeta = c.zeta;
  cam.width = c.width;
  cam.height = c.height;
  return cam;
}

/// Throws std::invalid_argument naming what is wrong: a non-finite intrinsic, a non-positive focal length or size.
/// `what` prefixes the message ("FeatureTracker camera").
void validate(const Camera& camera, const char* what);

/// Normalized undistorted image points [x/z, y/z] of distorted pixels (vio::undistort, Gauss-Newton).
std::vector<Eigen::Vector2d> undistort(const Camera& camera, const std::vector<Eigen::Vector2d>& pixels);

}  // namespace coopnav::frontend
