// The front end on the real EuRoC clip (euroc_micro: 95 stereo frames of V1_01_easy), checked against the ground
// truth (GT body poses + the cameras' T_B_C), not against the front end's own estimates:
//   * cam0 tracks: the clip is the stationary start of V1_01 (the ground truth moves < 2 mm and < 0.1 deg over the
//     4.7 s), so the epipolar (Sampson) error against the GT relative pose is degenerate (no baseline). The check is
//     the transfer error of every track from its first to its last observation through the GT rotation
//     x_last ~ R_Cl_Cf x_first: the translation's parallax is below 0.3 px for anything beyond 1.5 m. It bounds drift
//     and mismatches of the tracker on real images; motion accuracy is the synthetic tests' job.
//   * cam0 <-> cam1 matching at each time stamp: the Sampson error w.r.t. the stereo geometry of the two T_B_C
//     (11 cm baseline, a real epipolar constraint), and a triangulated depth in front of both cameras.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <opencv2/imgcodecs.hpp>

#include "../support/test_data.hpp"
#include "coopnav/datasets/euroc.hpp"
#include "coopnav/frontend/cross_matcher.hpp"
#include "coopnav/frontend/feature_tracker.hpp"
#include "coopnav/vio/quat.hpp"

namespace fs = std::filesystem;
using namespace coopnav;
using namespace coopnav::frontend;

namespace {

fs::path micro_root() { return coopnav::test::euroc_clip() / "mav0"; }
fs::path micro_truth() { return coopnav::test::euroc_clip_truth(); }

/// Sampson error (normalized units) of x1 <-> x0 under E, x1^T E x0 = 0.
double sampson(const Eigen::Matrix3d& E, const Eigen::Vector2d& x0, const Eigen::Vector2d& x1) {
  const Eigen::Vector3d a = x0.homogeneous(), b = x1.homogeneous();
  const Eigen::Vector3d Ea = E * a, Etb = E.transpose() * b;
  const double r = b.dot(Ea);
  return std::abs(r) / std::sqrt(Ea.x() * Ea.x() + Ea.y() * Ea.y() + Etb.x() * Etb.x() + Etb.y() * Etb.y());
}

}  // namespace

TEST(FrontendEuroc, TracksAndStereoMatchesAgreeWithGroundTruth) {
  COOPNAV_NEEDS_DATA(fs::is_directory(micro_root()) && fs::is_regular_file(micro_truth()),
                     "EuRoC clip " << micro_root() << " or its ground truth " << micro_truth() << " is absent");
  datasets::EurocOptions opt;
  opt.skip_missing_images = true;
  opt.ground_truth = micro_truth().string();
  const datasets::EurocSequence seq = datasets::read_euroc(micro_root().string(), opt);
  ASSERT_EQ(seq.cameras.size(), 2u);
  const auto& c0 = seq.cameras[0];
  const auto& c1 = seq.cameras[1];
  ASSERT_EQ(c0.images.size(), 95u);
  const Camera cam0 = camera_of(c0.calib), cam1 = camera_of(c1.calib);
  const Eigen::Isometry3d T_B_C0(c0.calib.T_B_C), T_B_C1(c1.calib.T_B_C);

  FeatureTracker t0(cam0), t1(cam1, [] {
    TrackerOptions o;
    o.first_id = 1'000'000;
    return o;
  }());
  const CrossMatcher matcher;
  struct Obs {
    std::size_t frame;
    Eigen::Vector2d x, px;
  };
  std::map<std::uint64_t, std::vector<Obs>> tracks;
  std::vector<Eigen::Isometry3d> T_W_C0;
  int stereo_matches = 0, stereo_ok = 0;
  double features = 0.0;
  for (std::size_t k = 0; k < c0.images.size(); ++k) {
    ASSERT_EQ(c0.images[k].t_ns, c1.images[k].t_ns);
    const cv::Mat i0 = cv::imread(c0.images[k].path, cv::IMREAD_GRAYSCALE);
    const cv::Mat i1 = cv::imread(c1.images[k].path, cv::IMREAD_GRAYSCALE);
    const auto T_W_B = datasets::interpolate_pose(seq.ground_truth, c0.images[k].t_ns);
    ASSERT_TRUE(T_W_B.has_value());
    T_W_C0.push_back(*T_W_B * T_B_C0);
    const FrameTracks f0 = t0.track(i0), f1 = t1.track(i1);
    features += static_cast<double>(f0.features.size());
    for (const auto& f : f0.features) tracks[f.id].push_back(Obs{k, f.normalized, f.pixel});

    // Stereo: x1 = R x0 + t with T_C1_C0 = T_B_C1^-1 T_B_C0; E = [t]x R.
    const CrossMatches m = matcher.match_images(i0, cam0, f0.features, i1, cam1, f1.features);
    const Eigen::Isometry3d T_C1_C0 = T_B_C1.inverse() * T_B_C0;
    const Eigen::Matrix3d E = vio::skew(T_C1_C0.translation()) * T_C1_C0.linear();
    std::map<std::uint64_t, Eigen::Vector2d> n0, n1;
    for (const auto& f : f0.features) n0[f.id] = f.normalized;
    for (const auto& f : f1.features) n1[f.id] = f.normalized;
    for (const auto& c : m.matches) {
      ++stereo_matches;
      const Eigen::Vector2d& x0 = n0.at(c.id_a);
      const Eigen::Vector2d& x1 = n1.at(c.id_b);
      // Depth of the point in C0 from the two rays (least squares on x1 ~ R x0 z + t).
      const Eigen::Vector3d r = T_C1_C0.linear() * x0.homogeneous();
      Eigen::Matrix<double, 3, 2> A;
      A.col(0) = r;
      A.col(1) = -x1.homogeneous();
      const Eigen::Vector2d z = A.colPivHouseholderQr().solve(-T_C1_C0.translation());
      const double err_px = sampson(E, x0, x1) * 0.5 * (cam0.focal() + cam1.focal());
      if (err_px < 2.0 && z.x() > 0.3 && z.y() > 0.3 && z.x() < 30.0) ++stereo_ok;
    }
  }
  features /= static_cast<double>(c0.images.size());

  // Tracks: length, and transfer error first -> last observation through the GT rotation.
  int n_tracks = 0, n_checked = 0, n_within = 0;
  double length = 0.0;
  for (const auto& [id, obs] : tracks) {
    ++n_tracks;
    length += static_cast<double>(obs.size());
    if (obs.size() < 2) continue;
    const Obs& f = obs.front();
    const Obs& l = obs.back();
    const Eigen::Matrix3d R_Cl_Cf = T_W_C0[l.frame].linear().transpose() * T_W_C0[f.frame].linear();
    const Eigen::Vector3d ray = R_Cl_Cf * f.x.homogeneous();
    const Eigen::Vector2d pred = vio::distort(cam0.model, cam0.zeta, ray.hnormalized());
    ++n_checked;
    if ((pred - l.px).norm() < 1.0) ++n_within;
  }
  length /= n_tracks;
  const double frac_track = static_cast<double>(n_within) / n_checked;
  const double frac_stereo = stereo_matches ? static_cast<double>(stereo_ok) / stereo_matches : 0.0;
  std::printf("cam0: %.1f features/frame, %d track ids, mean length %.2f frames, %.1f %% of %d tracks within 1 px of "
              "the GT-rotation transfer; stereo: %d matches (%.1f per pair), %.1f %% consistent with the T_B_C "
              "geometry\n",
              features, n_tracks, length, 100 * frac_track, n_checked, stereo_matches,
              stereo_matches / 95.0, 100 * frac_stereo);
  EXPECT_GE(features, 140.0);          // the budget of 150 is nearly always full in this textured room
  EXPECT_GE(length, 8.0);              // a still camera: tracks run to the window of 11 (ids re-issued)
  EXPECT_LE(length, 11.0);
  EXPECT_GE(frac_track, 0.95);
  EXPECT_GE(stereo_matches / 95.0, 20.0);
  EXPECT_GE(frac_stereo, 0.95);
}
