#include "coopnav/frontend/feature_tracker.hpp"

#include <algorithm>
#include <chrono>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>
#include <stdexcept>
#include <string>

#include "coopnav/frontend/cross_matcher.hpp"

namespace coopnav::frontend {

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

std::string type_name(int type) {
  switch (type) {
    case CV_8UC1: return "CV_8UC1";
    case CV_8UC3: return "CV_8UC3";
    case CV_8UC4: return "CV_8UC4";
    case CV_16UC1: return "CV_16UC1";
    case CV_32FC1: return "CV_32FC1";
    default: return "type " + std::to_string(type);
  }
}

void check_options(const TrackerOptions& o) {
  auto bad = [](const std::string& what) { throw std::invalid_argument("FeatureTracker options: " + what); };
  if (o.max_features <= 0) bad("max_features must be positive");
  if (o.track_window < 0) bad("track_window must be >= 0 (0: unlimited)");
  if (o.grid_cols <= 0 || o.grid_rows <= 0) bad("grid_cols and grid_rows must be positive");
  if (o.min_distance_px < 0) bad("min_distance_px must be >= 0");
  if (o.fast_threshold <= 0) bad("fast_threshold must be positive");
  if (o.border_px < 3) bad("border_px must be >= 3 (FAST circle)");
  if (o.klt_window < 3 || o.klt_window % 2 == 0) bad("klt_window must be odd and >= 3");
  if (o.klt_levels < 0) bad("klt_levels must be >= 0");
  if (o.klt_iterations <= 0 || !(o.klt_epsilon > 0.0)) bad("klt_iterations and klt_epsilon must be positive");
  if (!(o.max_fb_error_px > 0.0)) bad("max_fb_error_px must be positive");
  if (!(o.ransac_threshold_px > 0.0) || !(o.ransac_confidence > 0.0 && o.ransac_confidence < 1.0)) {
    bad("ransac_threshold_px must be positive and ransac_confidence in (0, 1)");
  }
}

Eigen::Vector2d to_eigen(const cv::Point2f& p) { return Eigen::Vector2d(p.x, p.y); }

}  // namespace

void check_image(const cv::Mat& image, int width, int height, const char* what) {
  if (image.empty()) throw std::invalid_argument(std::string(what) + ": empty image");
  if (image.type() != CV_8UC1) {
    throw std::invalid_argument(std::string(what) + ": image must be 8-bit single channel (CV_8UC1), got " +
                                type_name(image.type()));
  }
  if (image.cols != width || image.rows != height) {
    throw std::invalid_argument(std::string(what) + ": image is " + std::to_string(image.cols) + "x" +
                                std::to_string(image.rows) + ", the camera's size is " + std::to_string(width) + "x" +
                                std::to_string(height));
  }
}

std::optional<std::vector<bool>> fundamental_inliers(const std::vector<Eigen::Vector2d>& a,
                                                     const std::vector<Eigen::Vector2d>& b, double threshold,
                                                     double confidence) {
  if (a.size() != b.size()) throw std::invalid_argument("fundamental_inliers: point lists differ in size");
  if (a.size() < 8) return std::nullopt;
  std::vector<cv::Point2f> pa, pb;
  pa.reserve(a.size());
  pb.reserve(b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    pa.emplace_back(static_cast<float>(a[k].x()), static_cast<float>(a[k].y()));
    pb.emplace_back(static_cast<float>(b[k].x()), static_cast<float>(b[k].y()));
  }
  std::vector<uchar> mask;
  const cv::Mat F = cv::findFundamentalMat(pa, pb, cv::FM_RANSAC, threshold, confidence, 2000, mask);
  if (F.empty() || mask.size() != a.size()) return std::nullopt;
  std::vector<bool> in(a.size());
  for (std::size_t k = 0; k < a.size(); ++k) in[k] = mask[k] != 0;
  return in;
}

FeatureTracker::FeatureTracker(const Camera& camera, const TrackerOptions& options)
    : camera_(camera), options_(options), next_id_(options.first_id) {
  validate(camera_, "FeatureTracker camera");
  check_options(options_);
  if (camera_.width <= 2 * options_.border_px || camera_.height <= 2 * options_.border_px) {
    throw std::invalid_argument("FeatureTracker: image size is smaller than twice border_px");
  }
}

FrameTracks FeatureTracker::track(const cv::Mat& image) {
  // Everything that can reject the frame comes first: a rejected frame leaves the state untouched.
  check_image(image, camera_.width, camera_.height, "FeatureTracker::track");
  const TrackerOptions& o = options_;
  FrameTracks out;
  out.frame = frames_;

  // --- tracking: KLT forward, then backward from where it landed.
  auto t0 = Clock::now();
  const cv::Size win(o.klt_window, o.klt_window);
  std::vector<cv::Mat> pyramid;
  cv::buildOpticalFlowPyramid(image, pyramid, win, o.klt_levels, true, cv::BORDER_REFLECT_101, cv::BORDER_CONSTANT,
                              false);
  std::vector<cv::Point2f> points;
  std::vector<cv::Point2f> from;  // the previous pixel of each point (for RANSAC)
  std::vector<std::uint64_t> ids;
  std::vector<int> ages;
  std::vector<std::uint64_t> ended;
  if (!prev_points_.empty()) {
    const cv::TermCriteria crit(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, o.klt_iterations, o.klt_epsilon);
    std::vector<cv::Point2f> fwd;
    std::vector<uchar> st_f, st_b;
    std::vector<float> err;
    cv::calcOpticalFlowPyrLK(prev_pyramid_, pyramid, prev_points_, fwd, st_f, err, win, o.klt_levels, crit);
    std::vector<int> idx;
    std::vector<cv::Point2f> fwd_ok;
    for (std::size_t k = 0; k < fwd.size(); ++k) {
      if (st_f[k]) {
        idx.push_back(static_cast<int>(k));
        fwd_ok.push_back(fwd[k]);
      }
    }
    std::vector<cv::Point2f> back;
    std::vector<char> keep(prev_points_.size(), 0);
    if (!fwd_ok.empty()) {
      for (int k : idx) back.push_back(prev_points_[static_cast<std::size_t>(k)]);
      cv::calcOpticalFlowPyrLK(pyramid, prev_pyramid_, fwd_ok, back, st_b, err, win, o.klt_levels, crit,
                               cv::OPTFLOW_USE_INITIAL_FLOW);
      const float lo = static_cast<float>(o.border_px);
      const float hi_x = static_cast<float>(camera_.width - 1 - o.border_px);
      const float hi_y = static_cast<float>(camera_.height - 1 - o.border_px);
      for (std::size_t j = 0; j < idx.size(); ++j) {
        const std::size_t k = static_cast<std::size_t>(idx[j]);
        const cv::Point2f d = back[j] - prev_points_[k];
        const cv::Point2f& p = fwd_ok[j];
        keep[k] = st_b[j] && d.dot(d) <= o.max_fb_error_px * o.max_fb_error_px && p.x >= lo && p.y >= lo &&
                  p.x <= hi_x && p.y <= hi_y;
      }
    }
    for (std::size_t k = 0; k < prev_points_.size(); ++k) {
      if (keep[k]) {
        points.push_back(fwd[k]);
        from.push_back(prev_points_[k]);
        ids.push_back(prev_ids_[k]);
        ages.push_back(prev_ages_[k] + 1);
      } else {
        ended.push_back(prev_ids_[k]);
        ++out.lost_klt;
      }
    }
  }
  out.times.tracking_ms = ms_since(t0);

  // --- rejection: RANSAC on F between the undistorted previous and current points.
  t0 = Clock::now();
  std::vector<Eigen::Vector2d> px, norm;
  for (const auto& p : points) px.push_back(to_eigen(p));
  norm = undistort(camera_, px);
  if (o.reject_with_ransac && points.size() >= 8) {
    std::vector<Eigen::Vector2d> fpx;
    for (const auto& p : from) fpx.push_back(to_eigen(p));
    const auto in = fundamental_inliers(undistort(camera_, fpx), norm, o.ransac_threshold_px / camera_.focal(),
                                        o.ransac_confidence);
    if (in) {
      std::size_t w = 0;
      for (std::size_t k = 0; k < points.size(); ++k) {
        if (!(*in)[k]) {
          ended.push_back(ids[k]);
          ++out.rejected_ransac;
          continue;
        }
        points[w] = points[k];
        ids[w] = ids[k];
        ages[w] = ages[k];
        norm[w] = norm[k];
        ++w;
      }
      points.resize(w);
      ids.resize(w);
      ages.resize(w);
      norm.resize(w);
    }
  }
  out.times.rejection_ms = ms_since(t0);
  out.tracked = static_cast<int>(points.size());

  // A track that had its window ends; its feature goes on under a new id (issued in track order).
  for (std::size_t k = 0; k < points.size(); ++k) {
    if (o.track_window > 0 && ages[k] > o.track_window) {
      ended.push_back(ids[k]);
      ++out.ended_window;
      ids[k] = next_id_++;
      ages[k] = 1;
    }
  }

  // --- extraction where the grid lacks features.
  t0 = Clock::now();
  const std::size_t n_before = points.size();
  extract(image, points, ids, ages);
  out.extracted = static_cast<int>(points.size() - n_before);
  std::vector<Eigen::Vector2d> new_px;
  for (std::size_t k = n_before; k < points.size(); ++k) new_px.push_back(to_eigen(points[k]));
  const std::vector<Eigen::Vector2d> new_norm = undistort(camera_, new_px);
  norm.insert(norm.end(), new_norm.begin(), new_norm.end());
  out.times.extraction_ms = ms_since(t0);

  // Output by id (ids are issued in increasing order, so this is the order of creation).
  std::vector<std::size_t> order(points.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return ids[a] < ids[b]; });
  out.features.reserve(points.size());
  prev_points_.clear();
  prev_ids_.clear();
  prev_ages_.clear();
  for (std::size_t k : order) {
    out.features.push_back(TrackedFeature{ids[k], to_eigen(points[k]), norm[k], ages[k]});
    prev_points_.push_back(points[k]);
    prev_ids_.push_back(ids[k]);
    prev_ages_.push_back(ages[k]);
  }
  std::sort(ended.begin(), ended.end());
  out.ended = std::move(ended);
  prev_pyramid_ = std::move(pyramid);
  ++frames_;
  return out;
}

void FeatureTracker::extract(const cv::Mat& image, std::vector<cv::Point2f>& points, std::vector<std::uint64_t>& ids,
                             std::vector<int>& ages) {
  const TrackerOptions& o = options_;
  if (static_cast<int>(points.size()) >= o.max_features) return;
  const int cells = o.grid_cols * o.grid_rows;
  const int per_cell = (o.max_features + cells - 1) / cells;
  const double cw = static_cast<double>(camera_.width) / o.grid_cols;
  const double ch = static_cast<double>(camera_.height) / o.grid_rows;
  auto cell_of = [&](const cv::Point2f& p) {
    const int cx = std::clamp(static_cast<int>(p.x / cw), 0, o.grid_cols - 1);
    const int cy = std::clamp(static_cast<int>(p.y / ch), 0, o.grid_rows - 1);
    return cy * o.grid_cols + cx;
  };
  std::vector<int> count(static_cast<std::size_t>(cells), 0);
  // Free pixels: not within min_distance of a feature already held.
  cv::Mat free(camera_.height, camera_.width, CV_8UC1, cv::Scalar(255));
  for (const auto& p : points) {
    ++count[static_cast<std::size_t>(cell_of(p))];
    if (o.min_distance_px > 0) cv::circle(free, p, o.min_distance_px, cv::Scalar(0), cv::FILLED);
  }

  // Candidates of every cell that lacks features, strongest first (ties by position: deterministic).
  std::vector<std::vector<cv::KeyPoint>> cand(static_cast<std::size_t>(cells));
  const int b = o.border_px;
  for (int cy = 0; cy < o.grid_rows; ++cy) {
    for (int cx = 0; cx < o.grid_cols; ++cx) {
      const int c = cy * o.grid_cols + cx;
      if (count[static_cast<std::size_t>(c)] >= per_cell) continue;
      const int x0 = static_cast<int>(cx * cw), x1 = static_cast<int>((cx + 1) * cw);
      const int y0 = static_cast<int>(cy * ch), y1 = static_cast<int>((cy + 1) * ch);
      // The ROI reaches 3 px past the cell (FAST's circle) but corners are kept inside the cell and the border.
      const int rx0 = std::max(x0 - 3, b - 3), ry0 = std::max(y0 - 3, b - 3);
      const int rx1 = std::min(x1 + 3, camera_.width - b + 3), ry1 = std::min(y1 + 3, camera_.height - b + 3);
      if (rx1 - rx0 < 7 || ry1 - ry0 < 7) continue;
      const cv::Rect roi(rx0, ry0, rx1 - rx0, ry1 - ry0);
      std::vector<cv::KeyPoint>& kps = cand[static_cast<std::size_t>(c)];
      for (int threshold : {o.fast_threshold, std::max(1, o.fast_threshold / 4)}) {
        std::vector<cv::KeyPoint> raw;
        cv::FAST(image(roi), raw, threshold, true);
        kps.clear();
        for (auto& kp : raw) {
          kp.pt.x += static_cast<float>(rx0);
          kp.pt.y += static_cast<float>(ry0);
          if (kp.pt.x < x0 || kp.pt.x >= x1 || kp.pt.y < y0 || kp.pt.y >= y1) continue;
          if (kp.pt.x < b || kp.pt.y < b || kp.pt.x > camera_.width - 1 - b || kp.pt.y > camera_.height - 1 - b) {
            continue;
          }
          if (!free.at<uchar>(static_cast<int>(kp.pt.y), static_cast<int>(kp.pt.x))) continue;
          kps.push_back(kp);
        }
        if (!kps.empty()) break;
      }
      std::sort(kps.begin(), kps.end(), [](const cv::KeyPoint& a, const cv::KeyPoint& k) {
        if (a.response != k.response) return a.response > k.response;
        if (a.pt.y != k.pt.y) return a.pt.y < k.pt.y;
        return a.pt.x < k.pt.x;
      });
    }
  }

  // One per cell in turn, so that a short global budget is spread over the grid.
  std::vector<std::size_t> next(static_cast<std::size_t>(cells), 0);
  bool progress = true;
  while (progress && static_cast<int>(points.size()) < o.max_features) {
    progress = false;
    for (int c = 0; c < cells && static_cast<int>(points.size()) < o.max_features; ++c) {
      const std::size_t cs = static_cast<std::size_t>(c);
      if (count[cs] >= per_cell) continue;
      auto& kps = cand[cs];
      while (next[cs] < kps.size()) {
        const cv::Point2f p = kps[next[cs]++].pt;
        if (!free.at<uchar>(static_cast<int>(p.y), static_cast<int>(p.x))) continue;
        points.push_back(p);
        ids.push_back(next_id_++);
        ages.push_back(1);
        ++count[cs];
        if (o.min_distance_px > 0) cv::circle(free, p, o.min_distance_px, cv::Scalar(0), cv::FILLED);
        progress = true;
        break;
      }
    }
  }
}

vio::CameraFrame FeatureTracker::to_camera_frame(const FrameTracks& tracks, double t_cam, int cam) {
  vio::CameraFrame f;
  f.t_cam = t_cam;
  f.cam = cam;
  for (const auto& t : tracks.features) f.observations.push_back(vio::FeatureObservation{t.id, t.pixel});
  return f;
}

}  // namespace coopnav::frontend
