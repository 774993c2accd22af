#include "coopnav/frontend/cross_matcher.hpp"

#include <chrono>
#include <cmath>
#include <cstring>
#include <opencv2/features2d.hpp>
#include <stdexcept>
#include <string>

namespace coopnav::frontend {

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

static_assert(sizeof(OrbDescriptor) == 32, "descriptors are read as a contiguous n x 32 byte matrix");

/// A zero-copy n x 32 CV_8U view of the descriptors (BFMatcher does not write to it).
cv::Mat view(const std::vector<OrbDescriptor>& d) {
  if (d.empty()) return cv::Mat();
  return cv::Mat(static_cast<int>(d.size()), 32, CV_8U, const_cast<std::uint8_t*>(d.front().data()));
}

/// ORB's orientation: the angle (degrees) of the intensity centroid of the circular patch of radius r around
/// (x, y) (Rublee et al., ICCV 2011, sec. 3.2). The patch must lie inside the image.
float centroid_angle(const cv::Mat& image, int x, int y, int r) {
  double m01 = 0.0, m10 = 0.0;
  for (int v = -r; v <= r; ++v) {
    const int du = static_cast<int>(std::sqrt(static_cast<double>(r * r - v * v)));
    const uchar* row = image.ptr<uchar>(y + v);
    for (int u = -du; u <= du; ++u) {
      const double i = row[x + u];
      m10 += u * i;
      m01 += v * i;
    }
  }
  return cv::fastAtan2(static_cast<float>(m01), static_cast<float>(m10));
}

}  // namespace

std::vector<std::pair<int, int>> match_descriptors(const std::vector<OrbDescriptor>& a,
                                                   const std::vector<OrbDescriptor>& b, const MatcherOptions& options) {
  std::vector<std::pair<int, int>> out;
  if (a.empty() || b.empty()) return out;
  const cv::Mat da = view(a), db = view(b);
  cv::BFMatcher bf(cv::NORM_HAMMING, false);
  std::vector<std::vector<cv::DMatch>> ab;
  bf.knnMatch(da, db, ab, 2);
  std::vector<cv::DMatch> ba;
  if (options.cross_check) bf.match(db, da, ba);
  for (const auto& m : ab) {
    if (m.empty()) continue;
    const cv::DMatch& best = m[0];
    if (best.distance > static_cast<float>(options.max_hamming)) continue;
    if (m.size() > 1 && !(best.distance < options.ratio * m[1].distance)) continue;
    if (options.cross_check && ba[static_cast<std::size_t>(best.trainIdx)].trainIdx != best.queryIdx) continue;
    out.emplace_back(best.queryIdx, best.trainIdx);
  }
  return out;
}

CrossMatcher::CrossMatcher(const MatcherOptions& options) : options_(options) {
  if (!(options_.ratio > 0.0f && options_.ratio <= 1.0f)) throw std::invalid_argument("MatcherOptions: ratio must be in (0, 1]");
  if (options_.max_hamming < 0 || options_.max_hamming > 256) {
    throw std::invalid_argument("MatcherOptions: max_hamming must be in [0, 256]");
  }
  if (!(options_.ransac_threshold_px > 0.0) || !(options_.ransac_confidence > 0.0 && options_.ransac_confidence < 1.0)) {
    throw std::invalid_argument("MatcherOptions: ransac_threshold_px must be positive and ransac_confidence in (0, 1)");
  }
  if (options_.orb_patch_size < 7) throw std::invalid_argument("MatcherOptions: orb_patch_size must be >= 7");
}

FeatureSet CrossMatcher::describe(const cv::Mat& image, const Camera& camera,
                                  const std::vector<TrackedFeature>& features) const {
  validate(camera, "CrossMatcher::describe camera");
  check_image(image, camera.width, camera.height, "CrossMatcher::describe");
  const int half = options_.orb_patch_size / 2;
  // The rotated ORB pattern reaches half * sqrt(2) from the keypoint: keep that far inside the image.
  const int edge = static_cast<int>(std::ceil(half * std::sqrt(2.0))) + 1;
  std::vector<cv::KeyPoint> kps;
  for (std::size_t k = 0; k < features.size(); ++k) {
    const Eigen::Vector2d& p = features[k].pixel;
    if (!(p.x() >= edge && p.y() >= edge && p.x() < camera.width - edge && p.y() < camera.height - edge)) continue;
    const int x = static_cast<int>(std::lround(p.x())), y = static_cast<int>(std::lround(p.y()));
    cv::KeyPoint kp(cv::Point2f(static_cast<float>(p.x()), static_cast<float>(p.y())),
                    static_cast<float>(options_.orb_patch_size), centroid_angle(image, x, y, half), 0.0f, 0,
                    static_cast<int>(k));
    kps.push_back(kp);
  }
  FeatureSet set;
  set.focal_px = camera.focal();
  if (kps.empty()) return set;
  // One level: tracked features are at full resolution. edgeThreshold as above, so ORB drops none of them.
  cv::Ptr<cv::ORB> orb = cv::ORB::create(static_cast<int>(kps.size()), 1.2f, 1, edge, 0, 2, cv::ORB::HARRIS_SCORE,
                                         options_.orb_patch_size, 20);
  cv::Mat desc;
  orb->compute(image, kps, desc);
  if (!desc.empty() && (desc.cols != 32 || desc.type() != CV_8U)) {
    throw std::logic_error("CrossMatcher::describe: ORB returned descriptors of an unexpected size");
  }
  for (int r = 0; r < desc.rows; ++r) {
    const TrackedFeature& f = features[static_cast<std::size_t>(kps[static_cast<std::size_t>(r)].class_id)];
    set.ids.push_back(f.id);
    set.pixels.push_back(f.pixel);
    set.normalized.push_back(f.normalized);
    OrbDescriptor d;
    std::memcpy(d.data(), desc.ptr<std::uint8_t>(r), 32);
    set.descriptors.push_back(d);
  }
  return set;
}

CrossMatches CrossMatcher::match(const FeatureSet& a, const FeatureSet& b) const {
  for (const FeatureSet* s : {&a, &b}) {
    if (s->ids.size() != s->descriptors.size() || s->ids.size() != s->normalized.size()) {
      throw std::invalid_argument("CrossMatcher::match: a feature set's ids, normalized points and descriptors differ in count");
    }
    if (!(std::isfinite(s->focal_px) && s->focal_px > 0.0)) {
      throw std::invalid_argument("CrossMatcher::match: a feature set's focal_px is not a positive number");
    }
  }
  CrossMatches out;
  auto t0 = Clock::now();
  const auto pairs = match_descriptors(a.descriptors, b.descriptors, options_);
  out.match_ms = ms_since(t0);
  out.candidates = static_cast<int>(pairs.size());
  t0 = Clock::now();
  std::vector<Eigen::Vector2d> na, nb;
  for (const auto& [i, j] : pairs) {
    na.push_back(a.normalized[static_cast<std::size_t>(i)]);
    nb.push_back(b.normalized[static_cast<std::size_t>(j)]);
  }
  const double threshold = options_.ransac_threshold_px / std::sqrt(a.focal_px * b.focal_px);
  const auto in = fundamental_inliers(na, nb, threshold, options_.ransac_confidence);
  if (in) {
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      if (!(*in)[k]) continue;
      const auto [i, j] = pairs[k];
      const auto& da = a.descriptors[static_cast<std::size_t>(i)];
      const auto& db = b.descriptors[static_cast<std::size_t>(j)];
      int h = 0;
      for (int q = 0; q < 32; ++q) h += __builtin_popcount(static_cast<unsigned>(da[static_cast<std::size_t>(q)] ^ db[static_cast<std::size_t>(q)]));
      out.matches.push_back(CrossMatch{a.ids[static_cast<std::size_t>(i)], b.ids[static_cast<std::size_t>(j)], h});
    }
  }
  out.ransac_ms = ms_since(t0);
  return out;
}

CrossMatches CrossMatcher::match_images(const cv::Mat& image_a, const Camera& camera_a,
                                        const std::vector<TrackedFeature>& a, const cv::Mat& image_b,
                                        const Camera& camera_b, const std::vector<TrackedFeature>& b) const {
  const auto t0 = Clock::now();
  const FeatureSet sa = describe(image_a, camera_a, a);
  const FeatureSet sb = describe(image_b, camera_b, b);
  const double describe_ms = ms_since(t0);
  CrossMatches out = match(sa, sb);
  out.describe_ms = describe_ms;
  return out;
}

}  // namespace coopnav::frontend
