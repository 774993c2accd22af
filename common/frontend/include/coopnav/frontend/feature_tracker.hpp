// Feature tracking of one camera (Zhu et al., "Cooperative Visual-Inertial Odometry", ICRA 2021, sec. V-B:
// "Features were uniformly extracted using FAST [32] and tracked for each robot's image stream [...] with 8-point
// RANSAC to reject outliers. Up to 150 features were extracted and tracked over a sliding window with size 11.")
//
// Per frame, three stages, each timed:
//   tracking    pyramidal KLT (cv::calcOpticalFlowPyrLK) of the previous frame's features into this frame, and
//               back again: a track survives if both directions converge and the backward track returns within
//               max_fb_error_px of where it started (forward-backward check), inside the image;
//   rejection   RANSAC on the fundamental matrix between the previous and the current undistorted normalized points
//               (coopnav's camera model undistorts; threshold ransac_threshold_px converted by the focal length):
//               tracks off the epipolar geometry of the majority end;
//   extraction  FAST corners in the grid cells that hold fewer than their share of max_features, strongest first,
//               never closer than min_distance_px to a feature already held, taken one per cell in turn so that a
//               shortage of the global budget is spread over the image.
// A track is ended after track_window observations (the MSCKF window of Table I: it can use no more) and its feature
// goes on under a new id; track_window 0 never ends a track for its length.
//
// Ids are unique and increasing over the tracker's life (first_id, first_id + 1, ...). Everything is deterministic
// for the same images: OpenCV's FAST, KLT and RANSAC (fixed RNG state per call) are, and the order of features is
// fixed (tracked features by id, then new ones by grid order and response).
#pragma once

#include <cstdint>
#include <optional>
#include <opencv2/core.hpp>
#include <vector>

#include <Eigen/Dense>

#include "coopnav/frontend/camera.hpp"
#include "coopnav/vio/feature.hpp"

namespace coopnav::frontend {

struct TrackerOptions {
  int max_features = 150;  ///< Zhu et al. sec. V-B
  int track_window = 11;   ///< observations per track id at most (sec. V-B sliding window); 0: unlimited
  int grid_cols = 8;       ///< extraction grid; 752x480 -> 94x96 px cells
  int grid_rows = 5;
  int min_distance_px = 15;  ///< between any two features
  int fast_threshold = 20;   ///< FAST intensity threshold; a cell that yields nothing is retried at a quarter of it
  int border_px = 8;         ///< features are kept this far inside the image (KLT window, ORB patch)
  int klt_window = 21;       ///< px, square
  int klt_levels = 3;        ///< pyramid levels above the image (maxLevel)
  int klt_iterations = 30;
  double klt_epsilon = 0.01;
  double max_fb_error_px = 0.5;      ///< forward-backward
  bool reject_with_ransac = true;
  double ransac_threshold_px = 1.0;  ///< distance to the epipolar line, px (converted to normalized by the focal)
  double ransac_confidence = 0.99;
  std::uint64_t first_id = 0;  ///< ids of this tracker: first_id, first_id + 1, ... (distinct ranges per robot)
};

/// One feature of a frame.
struct TrackedFeature {
  std::uint64_t id = 0;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();       ///< distorted pixel
  Eigen::Vector2d normalized = Eigen::Vector2d::Zero();  ///< undistorted normalized image point [x/z, y/z]
  int age = 1;                                           ///< frames observed under this id, this one included
};

struct StageTimes {
  double extraction_ms = 0.0;
  double tracking_ms = 0.0;  ///< pyramid, forward and backward KLT
  double rejection_ms = 0.0; ///< undistortion and RANSAC
  double total_ms() const { return extraction_ms + tracking_ms + rejection_ms; }
};

struct FrameTracks {
  std::int64_t frame = 0;                  ///< 0, 1, ... frames accepted by this tracker
  std::vector<TrackedFeature> features;    ///< tracked (by id), then new
  std::vector<std::uint64_t> ended;        ///< ids seen in the previous frame and not in this one
  int tracked = 0;                         ///< features carried over from the previous frame
  int lost_klt = 0;                        ///< lost by KLT (no convergence, forward-backward, left the image)
  int rejected_ransac = 0;                 ///< ended by the RANSAC stage
  int ended_window = 0;                    ///< ended because they reached track_window (re-issued under new ids)
  int extracted = 0;                       ///< new features
  StageTimes times;
};

/// Tracks of one camera. Construct with its calibration; feed images in time order.
class FeatureTracker {
public:
  /// Throws std::invalid_argument for a bad camera or options.
  FeatureTracker(const Camera& camera, const TrackerOptions& options = {});

  /// Tracks into the next image (8-bit, single channel, the camera's size). A rejected image (std::invalid_argument
  /// naming what is wrong: empty, wrong type, wrong size) leaves the tracker as it was.
  FrameTracks track(const cv::Mat& image);

  /// The frame as coopnav_vio's MSCKF takes it (distorted pixels; the estimator's camera model undistorts).
  static vio::CameraFrame to_camera_frame(const FrameTracks& tracks, double t_cam, int cam);

  const Camera& camera() const { return camera_; }
  const TrackerOptions& options() const { return options_; }
  std::int64_t frames() const { return frames_; }

private:
  void extract(const cv::Mat& image, std::vector<cv::Point2f>& points, std::vector<std::uint64_t>& ids,
               std::vector<int>& ages) ;

  Camera camera_;
  TrackerOptions options_;
  std::vector<cv::Mat> prev_pyramid_;
  std::vector<cv::Point2f> prev_points_;
  std::vector<std::uint64_t> prev_ids_;
  std::vector<int> prev_ages_;
  std::uint64_t next_id_ = 0;
  std::int64_t frames_ = 0;
};

/// Inliers of RANSAC on the fundamental matrix between corresponding normalized points a[k] <-> b[k]
/// (cv::findFundamentalMat, FM_RANSAC; threshold in normalized units). Empty if it cannot decide: fewer than 8 pairs
/// or no model found (the tracker then keeps its tracks, the cross matcher drops its matches).
std::optional<std::vector<bool>> fundamental_inliers(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b,
                                      double threshold, double confidence);

}  // namespace coopnav::frontend
