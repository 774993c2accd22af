// Images with known truth for the front-end tests, made with OpenCV's own camera model (cv::undistortPoints,
// cv::projectPoints: independent of coopnav's vio::distort/undistort that the code under test uses).
//
//   textured_image   seeded random blobs, blurred: dense texture for KLT accuracy under a known image warp;
//   Scene            small textured squares in 3D (one per point, facing the first camera), ray-cast per pixel
//                    through the distorted camera of any pose: every pixel of every view knows the 3D point it sees,
//                    so a track or a match is checked against the projection of that point into the other view.
// Patch textures fade into the background at their edges, so point sampling does not alias at the borders.
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <vector>

#include "coopnav/frontend/camera.hpp"

namespace coopnav::test {

inline cv::Mat textured_image(int width, int height, std::uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat im(height, width, CV_8UC1, cv::Scalar(128));
  const int n = width * height / 300;
  for (int k = 0; k < n; ++k) {
    const cv::Point c(rng.uniform(0, width), rng.uniform(0, height));
    const int r = rng.uniform(3, 14);
    const int v = rng.uniform(0, 256);
    if (rng.uniform(0, 2)) {
      cv::circle(im, c, r, cv::Scalar(v), cv::FILLED, cv::LINE_AA);
    } else {
      cv::rectangle(im, cv::Rect(c.x - r, c.y - r, 2 * r, rng.uniform(3, 2 * r)), cv::Scalar(v), cv::FILLED);
    }
  }
  cv::GaussianBlur(im, im, cv::Size(0, 0), 1.2);
  return im;
}

/// A distorted pinhole camera as OpenCV describes it (radtan k1 k2 p1 p2).
struct CvCamera {
  cv::Matx33d K;
  cv::Vec4d dist;
  int width = 0, height = 0;
  frontend::Camera coopnav() const {
    frontend::Camera c;
    c.model = vio::DistortionModel::kRadTan;
    c.zeta << K(0, 0), K(1, 1), K(0, 2), K(1, 2), dist[0], dist[1], dist[2], dist[3];
    c.width = width;
    c.height = height;
    return c;
  }
};

/// EuRoC-like (strong barrel distortion), smaller image.
inline CvCamera euroc_like_camera(int width = 640, int height = 480) {
  CvCamera c;
  c.K = cv::Matx33d(400, 0, width / 2.0 + 3.5, 0, 401, height / 2.0 - 2.5, 0, 0, 1);
  c.dist = cv::Vec4d(-0.28, 0.07, 2e-4, 2e-5);
  c.width = width;
  c.height = height;
  return c;
}

struct Pose {
  Eigen::Matrix3d R_W_C = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_W_C = Eigen::Vector3d::Zero();
};

class Scene {
public:
  struct Patch {
    Eigen::Vector3d center, e1, e2;  ///< e1, e2: in-plane unit axes
    double half = 0.1;               ///< m
    cv::Mat texture;                 ///< CV_32F, values 0..255
  };

  /// `n` patches in front of `view` at depths [zmin, zmax], spread over its image.
  Scene(const CvCamera& cam, const Pose& view, int n, double zmin, double zmax, double half, std::uint64_t seed)
      : cam_(cam) {
    cv::RNG rng(seed);
    // Patches do not overlap in `view` (no occlusion corners, which belong to no 3D point).
    std::vector<std::pair<cv::Point2f, double>> taken;  // centre pixel, radius px
    for (int k = 0, tries = 0; k < n && tries < 200 * n; ++tries) {
      // A random pixel of the view, pulled back to a ray, at a random depth.
      const cv::Point2f px(static_cast<float>(rng.uniform(0.05, 0.95) * cam.width),
                           static_cast<float>(rng.uniform(0.05, 0.95) * cam.height));
      std::vector<cv::Point2f> in{px}, out;
      cv::undistortPoints(in, out, cam.K, cam.dist, cv::noArray(), cv::noArray(),
                          cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-12));
      const double z = rng.uniform(zmin, zmax);
      const double r_px = 1.5 * half * cam.K(0, 0) / z;
      bool free = true;
      for (const auto& [c, r] : taken) free = free && cv::norm(c - px) > r + r_px + 4.0;
      if (!free) continue;
      taken.emplace_back(px, r_px);
      ++k;
      Patch p;
      p.center = view.R_W_C * (z * Eigen::Vector3d(out[0].x, out[0].y, 1.0)) + view.p_W_C;
      // Facing the view, with a random in-plane rotation.
      const Eigen::Vector3d n_W = (view.p_W_C - p.center).normalized();
      Eigen::Vector3d a = n_W.cross(Eigen::Vector3d::UnitY()).normalized();
      const Eigen::Vector3d b = n_W.cross(a);
      const double th = rng.uniform(0.0, 2 * M_PI);
      p.e1 = std::cos(th) * a + std::sin(th) * b;
      p.e2 = n_W.cross(p.e1);
      p.half = half;
      // 6x6 random cells, upsampled smoothly, faded to the background over the outer 20 % of the square.
      cv::Mat cells(6, 6, CV_32F);
      for (int r = 0; r < 6; ++r)
        for (int c = 0; c < 6; ++c) cells.at<float>(r, c) = static_cast<float>(rng.uniform(10, 246));
      cv::resize(cells, p.texture, cv::Size(64, 64), 0, 0, cv::INTER_CUBIC);
      for (int r = 0; r < 64; ++r) {
        for (int c = 0; c < 64; ++c) {
          const double e = std::min(std::min(r, 63 - r), std::min(c, 63 - c)) / 63.0;  // 0 at the edge
          const double w = std::clamp(e / 0.2, 0.0, 1.0);
          const double s = w * w * (3 - 2 * w);
          float& v = p.texture.at<float>(r, c);
          v = static_cast<float>(kBackground + s * (std::clamp(v, 0.0f, 255.0f) - kBackground));
        }
      }
      patches_.push_back(p);
    }
  }

  /// The image of the scene from `pose`; `moved[k]` (if given) shifts patch k by that vector (m, world) in this
  /// image only: an independently moving object.
  cv::Mat render(const Pose& pose, const std::vector<Eigen::Vector3d>* moved = nullptr) const {
    const cv::Mat rays = rays_();
    cv::Mat im(cam_.height, cam_.width, CV_32F, cv::Scalar(kBackground));
    cv::Mat depth(cam_.height, cam_.width, CV_64F, cv::Scalar(1e30));
    for (std::size_t k = 0; k < patches_.size(); ++k) {
      Patch p = patches_[k];
      if (moved) p.center += (*moved)[k];
      const auto box = bbox_(pose, p);
      if (!box) continue;
      const Eigen::Vector3d n = p.e1.cross(p.e2);
      for (int y = box->y; y < box->y + box->height; ++y) {
        for (int x = box->x; x < box->x + box->width; ++x) {
          const cv::Vec2f r = rays.at<cv::Vec2f>(y, x);
          const Eigen::Vector3d d = pose.R_W_C * Eigen::Vector3d(r[0], r[1], 1.0);
          const double den = n.dot(d);
          if (std::abs(den) < 1e-12) continue;
          const double lambda = n.dot(p.center - pose.p_W_C) / den;
          if (lambda <= 0 || lambda >= depth.at<double>(y, x)) continue;
          const Eigen::Vector3d q = pose.p_W_C + lambda * d - p.center;
          const double u = q.dot(p.e1) / (2 * p.half) + 0.5, v = q.dot(p.e2) / (2 * p.half) + 0.5;
          if (u < 0 || u > 1 || v < 0 || v > 1) continue;
          depth.at<double>(y, x) = lambda;
          im.at<float>(y, x) = bilinear_(p.texture, u * 63.0, v * 63.0);
        }
      }
    }
    cv::Mat out;
    im.convertTo(out, CV_8U);
    return out;
  }

  struct Hit {
    std::size_t patch = 0;
    Eigen::Vector3d X = Eigen::Vector3d::Zero();
  };
  /// The world point seen at `pixel` from `pose` (the nearest patch hit) and its patch, if any; `moved` as render().
  std::optional<Hit> point_at(const Pose& pose, const Eigen::Vector2d& pixel,
                              const std::vector<Eigen::Vector3d>* moved = nullptr) const {
    std::vector<cv::Point2f> in{cv::Point2f(static_cast<float>(pixel.x()), static_cast<float>(pixel.y()))}, out;
    cv::undistortPoints(in, out, cam_.K, cam_.dist, cv::noArray(), cv::noArray(), crit_());
    const Eigen::Vector3d d = pose.R_W_C * Eigen::Vector3d(out[0].x, out[0].y, 1.0);
    double best = 1e30;
    std::optional<Hit> hit;
    for (std::size_t k = 0; k < patches_.size(); ++k) {
      Patch p = patches_[k];
      if (moved) p.center += (*moved)[k];
      const Eigen::Vector3d n = p.e1.cross(p.e2);
      const double lambda = n.dot(p.center - pose.p_W_C) / n.dot(d);
      if (!(lambda > 0) || lambda >= best) continue;
      const Eigen::Vector3d q = pose.p_W_C + lambda * d - p.center;
      if (std::abs(q.dot(p.e1)) > p.half || std::abs(q.dot(p.e2)) > p.half) continue;
      best = lambda;
      hit = Hit{k, pose.p_W_C + lambda * d};
    }
    return hit;
  }

  /// Distorted pixel of world point X from `pose`, by cv::projectPoints; empty behind the camera.
  std::optional<Eigen::Vector2d> project(const Pose& pose, const Eigen::Vector3d& X) const {
    const Eigen::Vector3d Xc = pose.R_W_C.transpose() * (X - pose.p_W_C);
    if (Xc.z() <= 0.05) return std::nullopt;
    std::vector<cv::Point3d> in{cv::Point3d(Xc.x(), Xc.y(), Xc.z())};
    std::vector<cv::Point2d> out;
    cv::projectPoints(in, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cam_.K, cam_.dist, out);
    return Eigen::Vector2d(out[0].x, out[0].y);
  }

  const std::vector<Patch>& patches() const { return patches_; }
  static constexpr float kBackground = 90.0f;

private:
  static cv::TermCriteria crit_() {
    return cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-12);
  }
  /// Normalized rays of every pixel, once per scene.
  const cv::Mat& rays_() const {
    if (rays_cache_.empty()) {
      std::vector<cv::Point2f> px;
      for (int y = 0; y < cam_.height; ++y)
        for (int x = 0; x < cam_.width; ++x) px.emplace_back(static_cast<float>(x), static_cast<float>(y));
      std::vector<cv::Point2f> out;
      cv::undistortPoints(px, out, cam_.K, cam_.dist, cv::noArray(), cv::noArray(), crit_());
      rays_cache_ = cv::Mat(cam_.height, cam_.width, CV_32FC2);
      for (int y = 0; y < cam_.height; ++y)
        for (int x = 0; x < cam_.width; ++x) {
          const cv::Point2f& o = out[static_cast<std::size_t>(y * cam_.width + x)];
          rays_cache_.at<cv::Vec2f>(y, x) = cv::Vec2f(o.x, o.y);
        }
    }
    return rays_cache_;
  }
  std::optional<cv::Rect> bbox_(const Pose& pose, const Patch& p) const {
    double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
    for (double a : {-1.0, 1.0}) {
      for (double b : {-1.0, 1.0}) {
        const auto px = project(pose, p.center + p.half * (a * p.e1 + b * p.e2));
        if (!px) return std::nullopt;
        x0 = std::min(x0, px->x()), y0 = std::min(y0, px->y()), x1 = std::max(x1, px->x()), y1 = std::max(y1, px->y());
      }
    }
    const cv::Rect r(cv::Point(static_cast<int>(std::floor(x0)) - 2, static_cast<int>(std::floor(y0)) - 2),
                     cv::Point(static_cast<int>(std::ceil(x1)) + 3, static_cast<int>(std::ceil(y1)) + 3));
    const cv::Rect clipped = r & cv::Rect(0, 0, cam_.width, cam_.height);
    if (clipped.area() == 0) return std::nullopt;
    return clipped;
  }
  static float bilinear_(const cv::Mat& t, double x, double y) {
    const int x0 = std::clamp(static_cast<int>(x), 0, t.cols - 2), y0 = std::clamp(static_cast<int>(y), 0, t.rows - 2);
    const double fx = x - x0, fy = y - y0;
    return static_cast<float>((1 - fy) * ((1 - fx) * t.at<float>(y0, x0) + fx * t.at<float>(y0, x0 + 1)) +
                              fy * ((1 - fx) * t.at<float>(y0 + 1, x0) + fx * t.at<float>(y0 + 1, x0 + 1)));
  }

  CvCamera cam_;
  std::vector<Patch> patches_;
  mutable cv::Mat rays_cache_;
};

}  // namespace coopnav::test
