// Image renderer of the VIO simulator: 8-bit grey images of a static map of 3D points, with the truth a visual
// front end (corners, KLT tracks, descriptor matches) is scored against. docs/RENDER.md has the design.
//
// Scene. Every map point G_p_f is a textured disk of diameter patch_size (metres, the same for all points) on
// a plane through G_p_f with a normal G_n_f fixed in the world (sim_render.hpp: towards the camera of the first
// frame that observes the point, the view the simulator created it for), so every texture point is a static 3D
// point and the disk foreshortens as the camera moves round it; without normals, each disk faces the camera
// (a billboard). In-plane axes are tied to the world (e2 = world "down" projected into the plane, e1 = n x e2),
// so the texture turns in the image when the camera rolls. Disks are two-sided (seen from behind: mirrored).
// Behind all disks: a low-contrast texture at infinity (a function of the ray direction in the world frame).
// Texture of map id i: a function of (texture_seed, i) only, so every robot of a team sees the same point
// alike. Its centre is the apex of a contrasting 135-degree wedge (a corner FAST finds on its apex), alone
// within 0.55 of the radius; the outer ring carries long-wave seeded value noise (descriptor distinctiveness);
// contrast and opacity fade out towards the rim so the disk outline makes no corners.
//
// Imaging. Inverse mapping through the one camera model (coopnav/vio/camera_model.hpp): each pixel centre
// (integer coordinates, as OpenCV and the simulator's pixels) -> undistort (precomputed once per calibration) ->
// ray -> intersection with each disk plane -> texture. The texture's step edges are pre-filtered by a ramp one
// pixel wide (the box filter of the pixel), so edge positions, and so the corner, are resolved below a pixel:
// the disk centre is exactly the pixel (8)-(9) of G_p_f. Disks are composited front to back (sorted by
// distance), which also gives, per point, how much of it nearer disks hide.
#pragma once

#include <Eigen/Dense>
#include <cstddef>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "coopnav/vio/state.hpp"

namespace coopnav::render {

/// World -> camera:  C_x = R_C_G (G_x - p_G_C).
struct CameraPose {
  Eigen::Matrix3d R_C_G = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_G_C = Eigen::Vector3d::Zero();
};

/// The pose of a camera with extrinsics (q_C_I, p_C_I) on an IMU at (q_I_G, p_G_I), as in (9).
CameraPose camera_pose(const vio::JplQuat& q_I_G, const Eigen::Vector3d& p_G_I, const vio::CameraCalib& calib);

struct RenderOptions {
  double patch_size = 0.0;         ///< m, disk diameter of every map point; <= 0: patch_px at patch_depth
  double patch_px = 20.0;          ///< px, diameter of a disk at patch_depth on the optical axis (if patch_size <= 0)
  double patch_depth = 6.5;        ///< m (the middle of the simulator's default depths, 3-10 m)
  std::uint64_t texture_seed = 1;  ///< textures depend on (texture_seed, map id) only
  double background_mean = 128.0;  ///< grey levels
  double background_contrast = 12.0;  ///< grey levels, amplitude of the background texture (0: flat)
  double noise_sigma = 0.0;        ///< grey levels, white Gaussian pixel noise (seeded by noise_seed, stream)
  std::uint64_t noise_seed = 1;
  double near_clip = 0.2;          ///< m; nearer points are not drawn (the simulator's visibility limit)
  double core_radius_px = 4.0;     ///< occlusion of a point is judged on this disk around its centre
};

/// Diameter (m) that makes a point at `depth` on the optical axis cover `pixels` pixels.
double patch_size_for(const vio::CameraCalib& calib, double depth, double pixels);

enum class Visibility {
  kVisible,         ///< no nearer disk reaches the core disk around the centre
  kPartlyOccluded,  ///< some nearer disk covers part of the core (the corner may be disturbed)
  kOccluded,        ///< a nearer disk hides the centre (transmittance there < 0.5)
};

/// Truth of one map point whose noise-free pixel lies in the image (0 <= x < width, 0 <= y < height).
struct PointTruth {
  std::size_t id = 0;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  ///< noise-free (8)-(9): the disk centre
  double depth = 0.0;             ///< z of C_p_f, m
  double radius_px = 0.0;         ///< apparent disk radius at the centre, px (mean over the two texture axes)
  double visible_fraction = 1.0;  ///< lowest transmittance of nearer disks over the core disk, in [0, 1]
  double incidence_deg = 0.0;     ///< angle between the disk's normal and the line of sight (0: facing)
  Visibility visibility = Visibility::kVisible;
};

struct RenderedImage {
  cv::Mat image;                   ///< CV_8UC1, height x width
  std::vector<PointTruth> points;  ///< by increasing id
};

class Renderer {
public:
  /// Precomputes the ray of every pixel. Throws std::invalid_argument on a non-positive image size, non-finite
  /// or non-positive focal lengths, non-positive patch size, negative noise, or a calibration that cannot be
  /// inverted at the image centre.
  Renderer(const vio::CameraCalib& calib, const RenderOptions& options);

  /// Renders the map (G_p_f by id) with disk normals G_n_f (unit, by id; empty: billboards facing the camera)
  /// seen from `pose`. Pixel noise (if any) is drawn from the stream (noise_seed, noise_stream). Throws
  /// std::invalid_argument on a non-finite or non-orthonormal pose, a non-finite map point, or normals that are
  /// not unit vectors or not one per point.
  RenderedImage render(const std::vector<Eigen::Vector3d>& G_p_f, const std::vector<Eigen::Vector3d>& G_n_f,
                       const CameraPose& pose, std::uint64_t noise_stream = 0) const;

  const vio::CameraCalib& calib() const { return calib_; }
  const RenderOptions& options() const { return options_; }
  double patch_size() const { return patch_size_; }  ///< m, the diameter in use

private:
  vio::CameraCalib calib_;
  RenderOptions options_;
  double patch_size_ = 0.0;
  std::vector<float> ray_u_, ray_v_;  ///< undistorted normalized point of every pixel centre (NaN: not inverted)
  double uv_valid_ = 0.0;  ///< distort() is one-to-one inside |uv| < uv_valid_ (bounding boxes use it)
  double tan_fov_ = 0.0;   ///< largest |uv| of any pixel
};

}  // namespace coopnav::render
