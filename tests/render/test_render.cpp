// Renderer (coopnav/render): every check measures the image with an independent method (OpenCV's cornerSubPix
// and FAST, pixel statistics, ORB descriptors) and compares it with the simulator's noise-free projection
// (8)-(9) or with geometry set up by hand.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <vector>

#include "../vio/vio_test_data.hpp"
#include "coopnav/render/sim_render.hpp"
#include "coopnav/vio/camera_model.hpp"

using namespace coopnav;
using namespace coopnav::render;
using vio_test::traj;

namespace {

// TUM VI cam0 (512x512, equidistant), the camera of the TUM VI room sequences.
vio::CameraCalib tum_vi_camera() {
  vio::CameraCalib c = vio_sim::VioSimConfig::default_camera();
  c.model = vio::DistortionModel::kEquidistant;
  c.zeta << 190.97847715128717, 190.9733070521226, 254.93170605935475, 256.8974428996504, 0.0034823894022493434,
      0.0007150348452162257, -0.0020532361418706202, 0.00020293673591811182;
  c.width = 512;
  c.height = 512;
  return c;
}

vio::CameraCalib pinhole_camera() {
  vio::CameraCalib c;
  c.zeta << 460.0, 460.0, 376.0, 240.0, 0.0, 0.0, 0.0, 0.0;
  return c;
}

// A camera looking level along world +x (image x = world -y, image y = world -z), and its points: textures are
// tied to world "down", so a camera looking straight up (the identity pose) would be the degenerate case.
CameraPose level_pose() {
  CameraPose p;
  p.R_C_G << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  return p;
}
Eigen::Vector3d world(const Eigen::Vector3d& C_p) { return level_pose().R_C_G.transpose() * C_p; }

vio_sim::VioSimConfig sim_config(const std::string& trajectory, const vio::CameraCalib& cam, double duration) {
  vio_sim::VioSimConfig cfg;
  cfg.trajectory_path = traj(trajectory);
  cfg.duration = duration;
  cfg.pixel_sigma = 0.0;  // the frames' pixels are then the noise-free projections
  cfg.camera = cam;
  return cfg;
}

// Points the checks use: unoccluded, big enough, and far enough from the border for a 7x7 (FAST) or larger
// window.
bool usable(const PointTruth& p, const vio::CameraCalib& c, double min_radius_px, double border) {
  return p.visibility == Visibility::kVisible && p.radius_px >= min_radius_px && p.pixel.x() >= border &&
         p.pixel.y() >= border && p.pixel.x() < c.width - border && p.pixel.y() < c.height - border;
}

struct ErrorStats {
  int n = 0;
  std::vector<double> errs;
  void add(double e) { ++n, errs.push_back(e); }
  double fraction_below(double x) const {
    return n ? static_cast<double>(std::count_if(errs.begin(), errs.end(), [x](double e) { return e < x; })) / n : 0.0;
  }
  double rms() const {
    double s = 0.0;
    for (double e : errs) s += e * e;
    return n ? std::sqrt(s / n) : 0.0;
  }
  double max() const { return n ? *std::max_element(errs.begin(), errs.end()) : 0.0; }
};

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

void check_corner_precision(const std::string& trajectory, const vio::CameraCalib& cam, const char* label) {
  const auto cfg = sim_config(trajectory, cam, 3.0);
  const vio_sim::VioSimulator sim(cfg);
  const SimRenderer r(sim, RenderOptions{});
  ErrorStats csp;
  for (std::size_t k : {0u, 9u, 18u, 27u}) {
    const RenderedFrame f = r.render(k);
    // The truth pixels are the simulator's noise-free pixels (pixel_sigma = 0).
    int matched = 0;
    for (const auto& o : sim.frames()[k].observations) {
      const PointTruth* p = find_point(f, o.id);
      ASSERT_NE(p, nullptr) << "observed id " << o.id << " is missing from the truth of frame " << k;
      EXPECT_LT((p->pixel - o.uv).norm(), 1e-8);
      ++matched;
    }
    EXPECT_GT(matched, 50);
    for (const auto& p : f.points) {
      if (!usable(p, cam, 6.0, 16.0) || p.incidence_deg > 60.0) continue;
      // cornerSubPix from the true pixel rounded and moved by one pixel, window inside the clean core.
      const int half = std::clamp(static_cast<int>(0.3 * p.radius_px), 2, 8);
      std::vector<cv::Point2f> pts{cv::Point2f(static_cast<float>(std::round(p.pixel.x()) + 1.0),
                                               static_cast<float>(std::round(p.pixel.y()) - 1.0))};
      cv::cornerSubPix(f.image, pts, cv::Size(half, half), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4));
      csp.add(std::hypot(pts[0].x - p.pixel.x(), pts[0].y - p.pixel.y()));
    }
  }
  std::printf("[%s] cornerSubPix vs projection: %d points, %.1f%% within 0.3 px, %.1f%% within 0.5 px, median "
              "%.3f px, RMS %.3f px, max %.3f px\n",
              label, csp.n, 100.0 * csp.fraction_below(0.3), 100.0 * csp.fraction_below(0.5), median(csp.errs),
              csp.rms(), csp.max());
  // cornerSubPix itself is pulled ~0.1-0.2 px into an obtuse wedge (seen on ideal supersampled wedges too),
  // so the bound is on the median and the 0.5 px fraction; the subpixel test below has no such bias.
  ASSERT_GT(csp.n, 100);
  EXPECT_LT(median(csp.errs), 0.25);
  EXPECT_GE(csp.fraction_below(0.3), 0.7);
  EXPECT_GE(csp.fraction_below(0.5), 0.85);
}

}  // namespace

TEST(Render, CornerLiesOnTheProjectionRadTan) {
  REQUIRE_DATA(traj("udel_gore"));
  check_corner_precision("udel_gore", vio_sim::VioSimConfig::default_camera(), "radtan 752x480");
}

TEST(Render, CornerLiesOnTheProjectionEquidistant) {
  REQUIRE_DATA(traj("dataset-room1_512_16"));
  check_corner_precision("dataset-room1_512_16", tum_vi_camera(), "equidistant 512x512");
}

// Subpixel positions are real: moving a disk by a fraction of a pixel moves its drawn image by the same amount,
// measured by the centroid of |I - background| (a first moment: the pre-filtered image moves it continuously;
// point-sampled texture would move it in whole-pixel jumps).
TEST(Render, SubpixelShiftsAreResolved) {
  const vio::CameraCalib cam = pinhole_camera();
  RenderOptions opt;
  opt.background_contrast = 0.0;
  const Renderer r(cam, opt);
  const double depth = 4.0;
  auto centroid = [&](double px, double py) {
    const RenderedImage img = r.render({world(Eigen::Vector3d((px - cam.zeta(2)) / cam.zeta(0) * depth,
                                                              (py - cam.zeta(3)) / cam.zeta(1) * depth, depth))},
                                       {}, level_pose());
    double w = 0.0, wx = 0.0, wy = 0.0;
    for (int y = 0; y < img.image.rows; ++y)
      for (int x = 0; x < img.image.cols; ++x) {
        const double m = std::abs(img.image.at<std::uint8_t>(y, x) - opt.background_mean);
        w += m, wx += m * x, wy += m * y;
      }
    return Eigen::Vector2d(wx / w, wy / w);
  };
  const Eigen::Vector2d ref = centroid(cam.zeta(2), cam.zeta(3));
  models::Rng rng(3);
  double worst = 0.0;
  for (int i = 0; i < 12; ++i) {
    const Eigen::Vector2d d(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
    worst = std::max(worst, (centroid(cam.zeta(2) + d.x(), cam.zeta(3) + d.y()) - ref - d).norm());
  }
  std::printf("subpixel shifts: worst error of the moved centroid %.3f px\n", worst);
  EXPECT_LT(worst, 0.025);  // 0.013 px measured; point-sampled edges (no pre-filter) give 0.048
}

// A point on the optical axis at several depths: the spread of |I - background| (a scale of the drawn disk that
// needs no edge detection) times the depth is constant.
TEST(Render, DiskSizeIsInverseDepth) {
  for (const vio::CameraCalib& cam : {pinhole_camera(), vio_sim::VioSimConfig::default_camera()}) {
    RenderOptions opt;
    opt.background_contrast = 0.0;
    const Renderer r(cam, opt);
    const CameraPose pose = level_pose();
    std::vector<double> scale_times_depth;
    for (double depth : {3.0, 4.5, 6.5, 9.0, 13.0}) {
      const Eigen::Vector2d uv = vio::undistort(cam.model, cam.zeta, Eigen::Vector2d(cam.zeta(2), cam.zeta(3)));
      const RenderedImage img = r.render({world(Eigen::Vector3d(uv.x() * depth, uv.y() * depth, depth))}, {}, pose);
      ASSERT_EQ(img.points.size(), 1u);
      double w = 0.0, wx = 0.0, wy = 0.0, wxx = 0.0;
      for (int y = 0; y < img.image.rows; ++y)
        for (int x = 0; x < img.image.cols; ++x) {
          const double m = std::abs(img.image.at<std::uint8_t>(y, x) - opt.background_mean);
          w += m, wx += m * x, wy += m * y;
        }
      const double mx = wx / w, my = wy / w;
      for (int y = 0; y < img.image.rows; ++y)
        for (int x = 0; x < img.image.cols; ++x) {
          const double m = std::abs(img.image.at<std::uint8_t>(y, x) - opt.background_mean);
          wxx += m * ((x - mx) * (x - mx) + (y - my) * (y - my));
        }
      const double spread = std::sqrt(wxx / w);  // px
      scale_times_depth.push_back(spread * depth);
      // The apparent radius of the truth follows the same law.
      EXPECT_NEAR(img.points[0].radius_px * depth, 0.5 * r.patch_size() * 0.5 * (cam.zeta(0) + cam.zeta(1)),
                  0.01 * img.points[0].radius_px * depth);
      std::printf("depth %5.1f m: radius %.2f px, spread %.2f px, spread*depth %.2f\n", depth,
                  img.points[0].radius_px, spread, spread * depth);
    }
    const auto [lo, hi] = std::minmax_element(scale_times_depth.begin(), scale_times_depth.end());
    EXPECT_LT(*hi / *lo, 1.04) << "disk size does not scale as 1/depth";
  }
}

// A near point in front of a far one: the truth says the far one is occluded, and the pixels around it are those
// of the near disk drawn alone.
TEST(Render, NearDiskHidesFarDisk) {
  const vio::CameraCalib cam = vio_sim::VioSimConfig::default_camera();
  const Renderer r(cam, RenderOptions{});
  const CameraPose pose = level_pose();
  const Eigen::Vector2d uv_far = vio::undistort(cam.model, cam.zeta, Eigen::Vector2d(300.0, 200.0));
  const Eigen::Vector2d uv_near = vio::undistort(cam.model, cam.zeta, Eigen::Vector2d(306.0, 203.0));
  const Eigen::Vector3d far = world(Eigen::Vector3d(uv_far.x() * 10.0, uv_far.y() * 10.0, 10.0));
  const Eigen::Vector3d near = world(Eigen::Vector3d(uv_near.x() * 4.0, uv_near.y() * 4.0, 4.0));
  const Eigen::Vector3d behind = world(Eigen::Vector3d(0.0, 0.0, -5.0));  // not drawn
  for (bool near_first : {true, false}) {  // the draw order follows depth, not ids
    const std::size_t i_near = near_first ? 0 : 1, i_far = near_first ? 1 : 0;
    std::vector<Eigen::Vector3d> both(2), near_only(2);
    both[i_near] = near, both[i_far] = far;
    near_only[i_near] = near, near_only[i_far] = behind;
    const RenderedImage a = r.render(both, {}, pose), b = r.render(near_only, {}, pose);
    ASSERT_EQ(a.points.size(), 2u);
    const PointTruth& pf = a.points[i_far];
    const PointTruth& pn = a.points[i_near];
    EXPECT_EQ(pf.id, i_far);
    EXPECT_EQ(pf.visibility, Visibility::kOccluded);
    EXPECT_LT(pf.visible_fraction, 1e-3);
    EXPECT_EQ(pn.visibility, Visibility::kVisible);
    EXPECT_NEAR(pf.pixel.x(), 300.0, 1e-6);
    // Inside the near disk's opaque part (r < 0.75 of its radius) nothing of the far disk shows.
    int compared = 0;
    for (int y = 0; y < cam.height; ++y)
      for (int x = 0; x < cam.width; ++x) {
        if (std::hypot(x - pn.pixel.x(), y - pn.pixel.y()) > 0.7 * pn.radius_px) continue;
        ++compared;
        ASSERT_EQ(a.image.at<std::uint8_t>(y, x), b.image.at<std::uint8_t>(y, x)) << x << "," << y;
      }
    EXPECT_GT(compared, 300);
    // ... while the far disk alone would have drawn there (its texture differs from the near one's).
    std::vector<Eigen::Vector3d> far_only(2, behind);
    far_only[i_far] = far;
    const RenderedImage c = r.render(far_only, {}, pose);
    EXPECT_EQ(c.points[0].visibility, Visibility::kVisible);
    double diff = 0.0;
    for (int y = 195; y <= 205; ++y)
      for (int x = 295; x <= 305; ++x) diff += std::abs(a.image.at<std::uint8_t>(y, x) - c.image.at<std::uint8_t>(y, x));
    EXPECT_GT(diff / 121.0, 10.0);
  }
  // Side by side: the far point's core is only partly covered by a near disk whose rim passes close by.
  const Eigen::Vector2d uv_side = vio::undistort(cam.model, cam.zeta, Eigen::Vector2d(300.0 + 18.0, 200.0));
  const RenderedImage d = r.render({far, world(Eigen::Vector3d(uv_side.x() * 4.0, uv_side.y() * 4.0, 4.0))}, {}, pose);
  EXPECT_EQ(d.points[0].visibility, Visibility::kPartlyOccluded) << d.points[0].visible_fraction;
}

// FAST (OpenCV, threshold 20, non-maximum suppression) finds the map points, and few other corners.
TEST(Render, FastFindsTheMapPoints) {
  REQUIRE_DATA(traj("udel_gore"));
  for (double noise : {0.0, 3.0}) {
    const auto cfg = sim_config("udel_gore", vio_sim::VioSimConfig::default_camera(), 3.0);
    const vio_sim::VioSimulator sim(cfg);
    RenderOptions opt;
    opt.noise_sigma = noise;
    const SimRenderer r(sim, opt);
    int n = 0, found = 0, kp_total = 0, kp_on_point = 0, kp_in_disk = 0, kp_background = 0;
    for (std::size_t k : {0u, 10u, 20u}) {
      const RenderedFrame f = r.render(k);
      std::vector<cv::KeyPoint> kps;
      cv::FAST(f.image, kps, 20, true);
      for (const auto& p : f.points) {
        if (!usable(p, cfg.camera, 5.0, 8.0)) continue;
        ++n;
        for (const auto& kp : kps)
          if (std::hypot(kp.pt.x - p.pixel.x(), kp.pt.y - p.pixel.y()) < 1.5) {
            ++found;
            break;
          }
      }
      for (const auto& kp : kps) {
        ++kp_total;
        double best = 1e9;
        bool in_disk = false;
        for (const auto& p : f.points) {
          const double dist = std::hypot(kp.pt.x - p.pixel.x(), kp.pt.y - p.pixel.y());
          best = std::min(best, dist);
          in_disk = in_disk || dist < p.radius_px + 1.0;
        }
        if (best < 1.5) ++kp_on_point;
        else if (in_disk) ++kp_in_disk;
        else ++kp_background;
      }
    }
    std::printf("noise %.1f: FAST recall %d / %d = %.1f%% (radius >= 5 px, unoccluded); keypoints %d: %d on a "
                "point, %d elsewhere on a disk, %d on the background\n",
                noise, found, n, 100.0 * found / std::max(1, n), kp_total, kp_on_point, kp_in_disk, kp_background);
    ASSERT_GT(n, 100);
    EXPECT_GE(found, 0.9 * n);
    EXPECT_LE(kp_background, 0.02 * kp_total + 3);
  }
}

TEST(Render, DeterministicAndDistinct) {
  const vio::CameraCalib cam = vio_sim::VioSimConfig::default_camera();
  RenderOptions opt;
  opt.noise_sigma = 2.0;
  const Renderer r1(cam, opt), r2(cam, opt);
  CameraPose pose;
  pose.R_C_G = Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 1.0, 0.1).normalized()).toRotationMatrix();
  pose.p_G_C = Eigen::Vector3d(0.5, -0.2, 1.0);
  models::Rng rng(42);
  std::vector<Eigen::Vector3d> map;
  for (int i = 0; i < 150; ++i) {
    const Eigen::Vector3d C_p(rng.uniform(-6, 6), rng.uniform(-4, 4), rng.uniform(3, 10));
    map.push_back(pose.R_C_G.transpose() * C_p + pose.p_G_C);
  }
  const RenderedImage a = r1.render(map, {}, pose, 5), b = r2.render(map, {}, pose, 5), c = r1.render(map, {}, pose, 6);
  ASSERT_EQ(a.image.total(), b.image.total());
  EXPECT_EQ(cv::norm(a.image, b.image, cv::NORM_INF), 0.0);  // same seed: the same bytes
  EXPECT_GT(cv::norm(a.image, c.image, cv::NORM_INF), 0.0);  // another noise stream
  RenderOptions opt2 = opt;
  opt2.noise_seed = 2;
  EXPECT_GT(cv::norm(a.image, Renderer(cam, opt2).render(map, {}, pose, 5).image, cv::NORM_INF), 0.0);

  // Different ids at the same place look different: grey levels differ, and the ORB descriptor of each id seen
  // from a slightly moved camera is nearest to its own (identification among all ids).
  opt.noise_sigma = 0.0;
  opt.background_contrast = 0.0;
  const Renderer r(cam, opt);
  const Eigen::Vector2d uv = vio::undistort(cam.model, cam.zeta, Eigen::Vector2d(376.0, 240.0));
  const Eigen::Vector3d at = world(Eigen::Vector3d(uv.x() * 3.5, uv.y() * 3.5, 3.5));
  CameraPose moved = level_pose();
  moved.R_C_G = Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitZ()).toRotationMatrix() * moved.R_C_G;  // roll
  moved.p_G_C = Eigen::Vector3d(0.1, 0.05, 0.03);
  const int ids = 40;
  std::vector<cv::Mat> imgs;
  cv::Mat desc_a, desc_b;
  auto orb = cv::ORB::create();
  for (int id = 0; id < ids; ++id) {
    std::vector<Eigen::Vector3d> m(static_cast<std::size_t>(id) + 1, world(Eigen::Vector3d(0.0, 0.0, -5.0)));
    m.back() = at;
    for (int v = 0; v < 2; ++v) {
      const RenderedImage img = r.render(m, {}, v == 0 ? level_pose() : moved);
      ASSERT_EQ(img.points.size(), 1u);
      if (v == 0) imgs.push_back(img.image);
      std::vector<cv::KeyPoint> kp{cv::KeyPoint(static_cast<float>(img.points[0].pixel.x()),
                                                static_cast<float>(img.points[0].pixel.y()), 31.0f)};
      cv::Mat d;
      orb->compute(img.image, kp, d);
      ASSERT_EQ(d.rows, 1);
      (v == 0 ? desc_a : desc_b).push_back(d);
    }
  }
  int identified = 0;
  double min_mean_abs = 1e9;
  for (int i = 0; i < ids; ++i) {
    int best = -1;
    double best_d = 1e9;
    for (int j = 0; j < ids; ++j) {
      const double dist = cv::norm(desc_b.row(i), desc_a.row(j), cv::NORM_HAMMING);
      if (dist < best_d) best_d = dist, best = j;
      if (j > i) min_mean_abs = std::min(min_mean_abs, cv::norm(imgs[i], imgs[j], cv::NORM_L1) / (M_PI * 19.0 * 19.0));
    }
    identified += best == i ? 1 : 0;
  }
  std::printf("textures of %d ids: %d identified by ORB from a moved camera; smallest mean |difference| on the "
              "disk %.1f grey levels\n",
              ids, identified, min_mean_abs);
  EXPECT_GE(identified, ids - 2);
  EXPECT_GT(min_mean_abs, 5.0);
}

// ORB descriptors at the true pixels of one frame find the same map points in the next frame.
TEST(Render, OrbMatchesAcrossFrames) {
  REQUIRE_DATA(traj("udel_gore"));
  const auto cfg = sim_config("udel_gore", vio_sim::VioSimConfig::default_camera(), 3.0);
  const vio_sim::VioSimulator sim(cfg);
  RenderOptions opt;
  opt.noise_sigma = 2.0;
  const SimRenderer r(sim, opt);
  auto orb = cv::ORB::create();
  auto describe = [&](const RenderedFrame& f, std::vector<std::size_t>& ids) {
    std::vector<cv::KeyPoint> kps;
    for (const auto& p : f.points)
      if (usable(p, cfg.camera, 5.0, 20.0)) {
        kps.emplace_back(static_cast<float>(p.pixel.x()), static_cast<float>(p.pixel.y()), 31.0f);
        kps.back().class_id = static_cast<int>(p.id);
      }
    cv::Mat d;
    orb->compute(f.image, kps, d);
    ids.clear();
    for (const auto& kp : kps) ids.push_back(static_cast<std::size_t>(kp.class_id));
    return d;
  };
  int n = 0, correct = 0;
  for (std::size_t k : {0u, 12u, 24u}) {
    std::vector<std::size_t> ia, ib;
    const cv::Mat da = describe(r.render(k), ia), db = describe(r.render(k + 1), ib);
    std::vector<cv::DMatch> m;
    cv::BFMatcher(cv::NORM_HAMMING, true).match(da, db, m);  // mutual nearest neighbours
    for (const auto& x : m) {
      ++n;
      correct += ia[static_cast<std::size_t>(x.queryIdx)] == ib[static_cast<std::size_t>(x.trainIdx)] ? 1 : 0;
    }
  }
  std::printf("ORB mutual nearest neighbours between consecutive frames: %d / %d correct (%.1f%%)\n", correct, n,
              100.0 * correct / std::max(1, n));
  ASSERT_GT(n, 100);
  EXPECT_GE(correct, 0.9 * n);
}

TEST(Render, BadInputThrows) {
  vio::CameraCalib cam = vio_sim::VioSimConfig::default_camera();
  cam.width = 0;
  EXPECT_THROW(Renderer(cam, RenderOptions{}), std::invalid_argument);
  cam = vio_sim::VioSimConfig::default_camera();
  cam.zeta(0) = std::nan("");
  EXPECT_THROW(Renderer(cam, RenderOptions{}), std::invalid_argument);
  cam = vio_sim::VioSimConfig::default_camera();
  RenderOptions bad;
  bad.noise_sigma = -1.0;
  EXPECT_THROW(Renderer(cam, bad), std::invalid_argument);
  bad = RenderOptions{};
  bad.patch_size = 0.0;
  bad.patch_depth = -1.0;
  EXPECT_THROW(Renderer(cam, bad), std::invalid_argument);

  const Renderer r(cam, RenderOptions{});
  const std::vector<Eigen::Vector3d> map{Eigen::Vector3d(0.0, 0.0, 5.0)};
  CameraPose nan_pose;
  nan_pose.p_G_C.x() = std::nan("");
  EXPECT_THROW(r.render(map, {}, nan_pose), std::invalid_argument);
  CameraPose scaled;
  scaled.R_C_G *= 1.1;
  EXPECT_THROW(r.render(map, {}, scaled), std::invalid_argument);
  CameraPose reflected;
  reflected.R_C_G(2, 2) = -1.0;
  EXPECT_THROW(r.render(map, {}, reflected), std::invalid_argument);
  EXPECT_THROW(r.render({Eigen::Vector3d(0.0, std::nan(""), 5.0)}, {}, CameraPose{}), std::invalid_argument);
  EXPECT_THROW(r.render(map, {Eigen::Vector3d(0.0, 0.0, 2.0)}, CameraPose{}), std::invalid_argument);  // not unit
  EXPECT_THROW(r.render(map, {Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitZ()}, CameraPose{}), std::invalid_argument);
  EXPECT_NO_THROW(r.render({}, {}, CameraPose{}));  // an empty map is the background alone
}

// 752x480 frames with ~120 points: the time per frame (reported; the bound is loose for a shared machine).
