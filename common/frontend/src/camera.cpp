#include "coopnav/frontend/camera.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace coopnav::frontend {

void validate(const Camera& camera, const char* what) {
  static const char* names[8] = {"fx", "fy", "cx", "cy", "d0", "d1", "d2", "d3"};
  for (int k = 0; k < 8; ++k) {
    if (!std::isfinite(camera.zeta[k])) {
      throw std::invalid_argument(std::string(what) + ": intrinsic " + names[k] + " is not finite (" +
                                  std::to_string(camera.zeta[k]) + ")");
    }
  }
  if (camera.zeta[0] <= 0.0 || camera.zeta[1] <= 0.0) {
    throw std::invalid_argument(std::string(what) + ": focal lengths fx, fy must be positive (" +
                                std::to_string(camera.zeta[0]) + ", " + std::to_string(camera.zeta[1]) + ")");
  }
  if (camera.width <= 0 || camera.height <= 0) {
    throw std::invalid_argument(std::string(what) + ": image size must be positive (" + std::to_string(camera.width) +
                                "x" + std::to_string(camera.height) + ")");
  }
}

std::vector<Eigen::Vector2d> undistort(const Camera& camera, const std::vector<Eigen::Vector2d>& pixels) {
  std::vector<Eigen::Vector2d> out;
  out.reserve(pixels.size());
  for (const auto& p : pixels) out.push_back(vio::undistort(camera.model, camera.zeta, p));
  return out;
}

}  // namespace coopnav::frontend
