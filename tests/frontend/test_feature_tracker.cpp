// FeatureTracker (frontend/feature_tracker.hpp) against images with known truth (synthetic_scene.hpp, made with
// OpenCV's camera model, not coopnav's): KLT accuracy under a known homography, the grid (every textured cell gets
// features, a blank one none, the minimum distance), ids over a sequence and the track window, determinism, the RANSAC
// stage rejecting patches that move off the epipolar geometry of a distorted 3D scene, and bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>

#include "coopnav/frontend/feature_tracker.hpp"
#include "synthetic_scene.hpp"

using namespace coopnav;
using namespace coopnav::frontend;

namespace {

Camera pinhole(int w, int h) {
  Camera c;
  c.model = vio::DistortionModel::kRadTan;
  c.zeta << 400, 400, w / 2.0, h / 2.0, 0, 0, 0, 0;
  c.width = w;
  c.height = h;
  return c;
}

std::map<std::uint64_t, TrackedFeature> by_id(const FrameTracks& f) {
  std::map<std::uint64_t, TrackedFeature> m;
  for (const auto& t : f.features) m[t.id] = t;
  return m;
}

test::Pose rotated(double roll_deg, double pitch_deg, double yaw_deg, const Eigen::Vector3d& p) {
  test::Pose pose;
  pose.R_W_C = (Eigen::AngleAxisd(yaw_deg * M_PI / 180, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(pitch_deg * M_PI / 180, Eigen::Vector3d::UnitX()) *
                Eigen::AngleAxisd(roll_deg * M_PI / 180, Eigen::Vector3d::UnitZ()))
                   .toRotationMatrix();
  pose.p_W_C = p;
  return pose;
}

}  // namespace

TEST(FeatureTracker, KltFollowsAKnownHomographyToSubpixel) {
  const int w = 640, h = 480;
  const cv::Mat a = test::textured_image(w, h, 7);
  // Rotation 1.5 deg about the centre, scale 1.01, shift (3.3, -2.7) px, a little perspective.
  const double th = 1.5 * M_PI / 180, s = 1.01;
  const cv::Matx33d C(1, 0, -w / 2.0, 0, 1, -h / 2.0, 0, 0, 1), Ci(1, 0, w / 2.0, 0, 1, h / 2.0, 0, 0, 1);
  const cv::Matx33d Hc(s * std::cos(th), -s * std::sin(th), 3.3, s * std::sin(th), s * std::cos(th), -2.7, 2e-6, -1e-6, 1);
  const cv::Matx33d H = Ci * Hc * C;
  cv::Mat b;
  cv::warpPerspective(a, b, H, a.size(), cv::INTER_CUBIC, cv::BORDER_REFLECT);

  FeatureTracker tracker(pinhole(w, h));
  const FrameTracks f0 = tracker.track(a);
  ASSERT_EQ(f0.features.size(), 150u);
  const FrameTracks f1 = tracker.track(b);
  const auto first = by_id(f0);
  int inside = 0, tracked = 0, within = 0;
  std::vector<double> errs;
  for (const auto& [id, t] : first) {
    const cv::Vec3d q = H * cv::Vec3d(t.pixel.x(), t.pixel.y(), 1.0);
    const Eigen::Vector2d truth(q[0] / q[2], q[1] / q[2]);
    if (truth.x() > 12 && truth.y() > 12 && truth.x() < w - 13 && truth.y() < h - 13) ++inside;
    for (const auto& u : f1.features) {
      if (u.id != id) continue;
      EXPECT_EQ(u.age, 2);
      ++tracked;
      errs.push_back((u.pixel - truth).norm());
      if (errs.back() < 0.3) ++within;
    }
  }
  std::sort(errs.begin(), errs.end());
  EXPECT_GE(tracked, 0.95 * inside) << "tracked " << tracked << " of " << inside;
  EXPECT_GE(within, 0.95 * tracked) << "median error " << errs[errs.size() / 2] << " px, max " << errs.back();
  // Normalized points are the pinhole back-projection of the pixels (no distortion here).
  for (const auto& u : f1.features) {
    EXPECT_NEAR(u.normalized.x(), (u.pixel.x() - w / 2.0) / 400.0, 1e-9);
    EXPECT_NEAR(u.normalized.y(), (u.pixel.y() - h / 2.0) / 400.0, 1e-9);
  }
}

TEST(FeatureTracker, GridCoversEveryTexturedCellAndKeepsTheMinimumDistance) {
  const int w = 640, h = 480;  // 8x5 grid: 80x96 px cells
  cv::Mat a = test::textured_image(w, h, 11);
  a(cv::Rect(2 * 80 - 10, 1 * 96 - 10, 80 + 20, 96 + 20)).setTo(cv::Scalar(128));  // cell (2, 1) and a margin: blank
  TrackerOptions opt;
  FeatureTracker tracker(pinhole(w, h), opt);
  const FrameTracks f0 = tracker.track(a);
  EXPECT_EQ(f0.features.size(), 150u);
  std::vector<int> per_cell(40, 0);
  for (const auto& t : f0.features) {
    ++per_cell[static_cast<std::size_t>(static_cast<int>(t.pixel.y() / 96) * 8 + static_cast<int>(t.pixel.x() / 80))];
    EXPECT_EQ(t.age, 1);
  }
  for (int c = 0; c < 40; ++c) {
    if (c == 1 * 8 + 2) {
      EXPECT_EQ(per_cell[static_cast<std::size_t>(c)], 0) << "blank cell";
    } else {
      EXPECT_GE(per_cell[static_cast<std::size_t>(c)], 3) << "cell " << c;  // 150 over 39 cells, <= 4 each
      EXPECT_LE(per_cell[static_cast<std::size_t>(c)], 4) << "cell " << c;
    }
  }
  double dmin = 1e9;
  for (std::size_t i = 0; i < f0.features.size(); ++i)
    for (std::size_t j = i + 1; j < f0.features.size(); ++j)
      dmin = std::min(dmin, (f0.features[i].pixel - f0.features[j].pixel).norm());
  EXPECT_GE(dmin, opt.min_distance_px);
  // The same image again: every track is kept and nothing is extracted (the budget is full).
  const FrameTracks f1 = tracker.track(a);
  EXPECT_EQ(f1.tracked, 150);
  EXPECT_EQ(f1.extracted, 0);
  EXPECT_TRUE(f1.ended.empty());
}

TEST(FeatureTracker, IdsAreStableUniqueAndWindowedAndRunsAreDeterministic) {
  const int w = 640, h = 480;
  const cv::Mat base = test::textured_image(w + 80, h + 60, 23);
  std::vector<cv::Mat> seq;
  for (int k = 0; k < 16; ++k) {  // the camera pans: the image moves 2.3 px left and 1.1 px up per frame
    cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 0, -2.3 * k, 0, 1, -1.1 * k);
    cv::Mat im;
    cv::warpAffine(base, im, m, cv::Size(w, h), cv::INTER_CUBIC);
    seq.push_back(im);
  }
  auto run = [&](std::vector<FrameTracks>& out) {
    TrackerOptions opt;
    opt.first_id = 1000;
    FeatureTracker tracker(pinhole(w, h), opt);
    for (const auto& im : seq) out.push_back(tracker.track(im));
  };
  std::vector<FrameTracks> r1, r2;
  run(r1);
  run(r2);
  std::set<std::uint64_t> issued, ended;
  std::map<std::uint64_t, TrackedFeature> prev;
  int window_ends = 0;
  for (std::size_t k = 0; k < r1.size(); ++k) {
    const FrameTracks& f = r1[k];
    std::set<std::uint64_t> here;
    const std::uint64_t max_before = issued.empty() ? 0 : *issued.rbegin();
    for (const auto& t : f.features) {
      EXPECT_TRUE(here.insert(t.id).second) << "id twice in frame " << k;
      EXPECT_GE(t.id, 1000u);
      EXPECT_FALSE(ended.count(t.id)) << "an ended id came back";
      EXPECT_LE(t.age, 11);
      if (t.age > 1) {
        ASSERT_TRUE(prev.count(t.id)) << "frame " << k;
        EXPECT_EQ(prev[t.id].age + 1, t.age);
        // The image moved by (-2.3, -1.1) px since the previous frame.
        EXPECT_LT((t.pixel - prev[t.id].pixel - Eigen::Vector2d(-2.3, -1.1)).norm(), 0.3);
      } else {
        EXPECT_TRUE(issued.empty() || t.id > max_before) << "a new feature must get a new id";
      }
    }
    for (const auto& t : f.features) issued.insert(t.id);
    for (auto id : f.ended) {
      EXPECT_TRUE(prev.count(id));
      EXPECT_FALSE(here.count(id));
      ended.insert(id);
    }
    window_ends += f.ended_window;
    if (k == 11) {
      EXPECT_GT(f.ended_window, 100) << "tracks born in frame 0 reach the window of 11 at frame 11";
    }
    prev.clear();
    for (const auto& t : f.features) prev[t.id] = t;
  }
  EXPECT_GT(window_ends, 0);
  // Bit-for-bit the same on a second run.
  ASSERT_EQ(r1.size(), r2.size());
  for (std::size_t k = 0; k < r1.size(); ++k) {
    ASSERT_EQ(r1[k].features.size(), r2[k].features.size());
    for (std::size_t j = 0; j < r1[k].features.size(); ++j) {
      EXPECT_EQ(r1[k].features[j].id, r2[k].features[j].id);
      EXPECT_EQ(r1[k].features[j].pixel, r2[k].features[j].pixel);
      EXPECT_EQ(r1[k].features[j].age, r2[k].features[j].age);
    }
    EXPECT_EQ(r1[k].ended, r2[k].ended);
  }
}

TEST(FeatureTracker, RansacRejectsPatchesMovingOffTheEpipolarGeometry) {
  // A distorted (EuRoC-like) camera moves 13 cm past 3D patches; 20 of them also move on their own, by 5 px across
  // their epipolar lines. KLT follows them (checked with RANSAC off), the RANSAC stage must end them.
  const test::CvCamera cam = test::euroc_like_camera();
  const test::Pose A;
  const test::Pose B = rotated(0.5, -0.7, 1.0, Eigen::Vector3d(0.12, 0.03, 0.05));
  const test::Scene scene(cam, A, 100, 3.0, 8.0, 0.25, 5);
  std::vector<Eigen::Vector3d> moved(scene.patches().size(), Eigen::Vector3d::Zero());
  std::vector<bool> is_moved(scene.patches().size(), false);
  for (std::size_t k = 0; k < scene.patches().size(); k += 7) {
    const Eigen::Vector3d& X = scene.patches()[k].center;
    const Eigen::Vector3d across = (B.p_W_C - A.p_W_C).cross(X - A.p_W_C).normalized();  // normal of the epipolar plane
    const double z = (B.R_W_C.transpose() * (X - B.p_W_C)).z();
    moved[k] = across * (5.0 * z / cam.K(0, 0));
    is_moved[k] = true;
  }
  const cv::Mat ia = scene.render(A), ib = scene.render(B, &moved);

  for (bool ransac : {false, true}) {
    TrackerOptions opt;
    opt.reject_with_ransac = ransac;
    FeatureTracker tracker(cam.coopnav(), opt);
    const FrameTracks f0 = tracker.track(ia);
    const FrameTracks f1 = tracker.track(ib);
    const auto next = by_id(f1);
    int moved0 = 0, moved_kept = 0, static0 = 0, static_kept = 0, accurate = 0;
    for (const auto& t : f0.features) {
      const auto hit = scene.point_at(A, t.pixel);
      if (!hit) continue;  // a corner on the background edge of a patch
      const auto truth = scene.project(B, hit->X + moved[hit->patch]);
      if (!truth || truth->x() < 12 || truth->y() < 12 || truth->x() > cam.width - 13 || truth->y() > cam.height - 13) {
        continue;
      }
      const bool mv = is_moved[hit->patch];
      (mv ? moved0 : static0)++;
      const auto it = next.find(t.id);
      if (it == next.end()) continue;
      (mv ? moved_kept : static_kept)++;
      if ((it->second.pixel - *truth).norm() < 0.5) ++accurate;
    }
    ASSERT_GE(moved0, 10);
    ASSERT_GE(static0, 80);
    SCOPED_TRACE(ransac ? "RANSAC on" : "RANSAC off");
    EXPECT_GE(accurate, 0.9 * (moved_kept + static_kept)) << "KLT within 0.5 px of the truth";
    EXPECT_GE(static_kept, 0.9 * static0) << static_kept << " of " << static0;
    if (ransac) {
      EXPECT_LE(moved_kept, 0.1 * moved0) << moved_kept << " of " << moved0 << " moving tracks kept";
      EXPECT_GE(f1.rejected_ransac, 0.9 * moved0);
    } else {
      EXPECT_GE(moved_kept, 0.8 * moved0) << "KLT follows the moving patches";
      EXPECT_EQ(f1.rejected_ransac, 0);
    }
  }
}

TEST(FeatureTracker, BadInputIsRejectedByNameAndLeavesTheStateUntouched) {
  Camera bad = pinhole(640, 480);
  bad.zeta[1] = std::numeric_limits<double>::quiet_NaN();
  try {
    FeatureTracker t(bad);
    ADD_FAILURE() << "NaN fy accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("intrinsic fy is not finite"), std::string::npos) << e.what();
  }
  TrackerOptions o;
  o.klt_window = 20;
  EXPECT_THROW(FeatureTracker(pinhole(640, 480), o), std::invalid_argument);

  const cv::Mat a = test::textured_image(640, 480, 3);
  cv::Mat b;
  const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, 1.7, 0, 1, -0.8);
  cv::warpAffine(a, b, shift, a.size(), cv::INTER_CUBIC);
  FeatureTracker ref(pinhole(640, 480)), t(pinhole(640, 480));
  ref.track(a);
  const FrameTracks expect = ref.track(b);
  t.track(a);
  const std::vector<std::pair<cv::Mat, std::string>> wrong = {
      {cv::Mat(), "empty image"},
      {cv::Mat(480, 640, CV_8UC3, cv::Scalar(0)), "got CV_8UC3"},
      {cv::Mat(480, 640, CV_32FC1, cv::Scalar(0)), "got CV_32FC1"},
      {cv::Mat(240, 320, CV_8UC1, cv::Scalar(0)), "image is 320x240, the camera's size is 640x480"},
  };
  for (const auto& [im, msg] : wrong) {
    try {
      t.track(im);
      ADD_FAILURE() << "accepted: " << msg;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(msg), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(t.frames(), 1);
  const FrameTracks got = t.track(b);
  EXPECT_EQ(got.frame, 1);
  ASSERT_EQ(got.features.size(), expect.features.size());
  for (std::size_t k = 0; k < got.features.size(); ++k) {
    EXPECT_EQ(got.features[k].id, expect.features[k].id);
    EXPECT_EQ(got.features[k].pixel, expect.features[k].pixel);
  }
}
