// Matching of features across robots (Zhu et al., ICRA 2021, sec. V-B: features "matched across different robots'
// images using ORB [33] with 8-point RANSAC to reject outliers"): the common features of CEC-VIO and DISC-VIO.
//
//   describe  ORB descriptors (cv::ORB::compute) at the pixels of the features a FeatureTracker tracks, with the
//             orientation of each patch by ORB's intensity centroid (so the descriptors are rotation invariant, as
//             robots see the scene at different rolls); no scale pyramid: tracked features live at level 0;
//   match     brute-force Hamming (cv::BFMatcher), Lowe's ratio test and a cross check, a maximum distance, then
//             RANSAC on the fundamental matrix between the two views' undistorted normalized points.
//
// A FeatureSet is what a robot would send: ids, normalized points, 32-byte descriptors (plain bytes) and the focal
// length that turns the pixel threshold of RANSAC into normalized units. No image is needed to match two sets.
#pragma once

#include <array>
#include <cstdint>
#include <opencv2/core.hpp>
#include <utility>
#include <vector>

#include <Eigen/Dense>

#include "coopnav/frontend/camera.hpp"
#include "coopnav/frontend/feature_tracker.hpp"

namespace coopnav::frontend {

using OrbDescriptor = std::array<std::uint8_t, 32>;  ///< 256 bits, as cv::ORB computes them

struct FeatureSet {
  std::vector<std::uint64_t> ids;
  std::vector<Eigen::Vector2d> pixels;      ///< distorted pixels (not needed to match; for display and checks)
  std::vector<Eigen::Vector2d> normalized;  ///< undistorted normalized points
  std::vector<OrbDescriptor> descriptors;
  double focal_px = 1.0;                    ///< of the camera, for the RANSAC threshold
  std::size_t size() const { return ids.size(); }
};

struct MatcherOptions {
  float ratio = 0.8f;       ///< best / second-best Hamming distance must be below this (Lowe's test)
  bool cross_check = true;  ///< the match must also be the best from B to A
  int max_hamming = 80;     ///< of 256 bits
  double ransac_threshold_px = 1.5;
  double ransac_confidence = 0.99;
  int orb_patch_size = 31;
};

/// Index pairs (into a, into b) of descriptor matches that pass the ratio test, the cross check and max_hamming;
/// ordered by the index into a. On the plain byte representation (what travels between robots).
std::vector<std::pair<int, int>> match_descriptors(const std::vector<OrbDescriptor>& a,
                                                   const std::vector<OrbDescriptor>& b, const MatcherOptions& options);

struct CrossMatch {
  std::uint64_t id_a = 0;
  std::uint64_t id_b = 0;
  int hamming = 0;
};

struct CrossMatches {
  std::vector<CrossMatch> matches;  ///< after RANSAC, by id_a
  int candidates = 0;               ///< descriptor matches before RANSAC
  double describe_ms = 0.0;         ///< filled by match_images
  double match_ms = 0.0;            ///< descriptor matching
  double ransac_ms = 0.0;
};

class CrossMatcher {
public:
  explicit CrossMatcher(const MatcherOptions& options = {});

  /// ORB descriptors of `features` in `image` (8-bit, single channel, the camera's size). Features too close to the
  /// border for an ORB patch are left out. Throws std::invalid_argument for a bad image or camera.
  FeatureSet describe(const cv::Mat& image, const Camera& camera, const std::vector<TrackedFeature>& features) const;

  /// Matches of two robots' feature sets (ratio test, cross check, RANSAC on F). Fewer than 8 candidates: no
  /// matches (nothing to verify them with).
  CrossMatches match(const FeatureSet& a, const FeatureSet& b) const;

  /// describe() both, then match(); describe_ms is the time of both descriptions.
  CrossMatches match_images(const cv::Mat& image_a, const Camera& camera_a, const std::vector<TrackedFeature>& a,
                            const cv::Mat& image_b, const Camera& camera_b, const std::vector<TrackedFeature>& b) const;

  const MatcherOptions& options() const { return options_; }

private:
  MatcherOptions options_;
};

/// The 8-bit single-channel check of every entry point: throws std::invalid_argument "<what>: ..." if `image` is
/// empty, not CV_8UC1, or not width x height.
void check_image(const cv::Mat& image, int width, int height, const char* what);

}  // namespace coopnav::frontend
