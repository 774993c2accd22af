// Rendered images of a simulated robot (coopnav_vio_sim): frame k of VioSimulator::frames() as seen from its true
// capture pose (VioSimulator::frame_pose), with the truth list a front end is scored against.
#pragma once

#include <cstddef>
#include <vector>

#include "coopnav/render/renderer.hpp"
#include "coopnav/vio_sim/vio_simulator.hpp"

namespace coopnav::render {

/// One rendered frame of a simulated robot.
struct RenderedFrame {
  std::size_t index = 0;  ///< into VioSimulator::frames()
  double t_cam = 0.0;     ///< camera-clock time stamp of the frame
  cv::Mat image;          ///< CV_8UC1
  /// Every map point whose noise-free pixel is in the image, by increasing id (renderer.hpp). The simulator's
  /// own frame lists at most features_per_frame of them (lowest ids first): `observed` says which.
  std::vector<PointTruth> points;
  std::vector<bool> observed;  ///< parallel to points: frames()[index] has an observation of this id
};

/// True world -> camera pose of frames()[k] (the pose its noise-free pixels come from).
CameraPose frame_camera_pose(const vio_sim::VioSimulator& sim, std::size_t k);

/// Disk normal of every map point (by id): towards the camera centre of the first frame that observes it, robots
/// in the order given, then frames in time order (the view the simulator created the point for); points no frame
/// observes face the first robot's first frame. Give every robot of a team the same list (one world).
std::vector<Eigen::Vector3d> first_view_normals(const std::vector<const vio_sim::VioSimulator*>& robots);

/// Renders the frames of one simulator (keeps a reference to it; the pixel rays are computed once). The pixel
/// noise of frame k is the stream (robot_id << 32 | k) of options.noise_seed, so robots and frames differ.
class SimRenderer {
public:
  /// Normals from first_view_normals({&sim}).
  SimRenderer(const vio_sim::VioSimulator& sim, const RenderOptions& options);
  /// Normals given (for a team: first_view_normals of all robots); empty: billboards.
  SimRenderer(const vio_sim::VioSimulator& sim, const RenderOptions& options, std::vector<Eigen::Vector3d> G_n_f);
  /// Throws std::out_of_range for k >= frames().size().
  RenderedFrame render(std::size_t k) const;
  const Renderer& renderer() const { return renderer_; }
  const std::vector<Eigen::Vector3d>& normals() const { return normals_; }

private:
  const vio_sim::VioSimulator& sim_;
  Renderer renderer_;
  std::vector<Eigen::Vector3d> normals_;
};

/// One frame, for a caller that needs only a few (builds the ray table each call, ~tens of ms).
RenderedFrame render_frame(const vio_sim::VioSimulator& sim, std::size_t k, const RenderOptions& options);

/// The truth of a rendered frame by map id (nullptr: that id is not in the image).
const PointTruth* find_point(const RenderedFrame& frame, std::size_t id);

}  // namespace coopnav::render
