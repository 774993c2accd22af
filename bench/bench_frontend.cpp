// Cost of the visual front end (common/frontend) on the real EuRoC clip (euroc_micro: 95 stereo frames of V1_01_easy,
// 752x480), one thread (cv::setNumThreads(1)). Issue 19 goals: <= 10 ms per frame for extraction + tracking +
// rejection, <= 5 ms per cross-robot matching of an image pair.
//
//   BM_TrackSequence  one FeatureTracker over the 95 cam0 frames per iteration (images decoded beforehand; /0 as
//                     recorded, a still camera; /1 panned by a few px per frame so that extraction works); the
//                     counters are the p50 / p95 over every frame of every iteration of each stage's steady_clock
//                     time (FrameTracks::times), in ms, and the track statistics of the run.
//   BM_CrossMatch     one cam0 <-> cam1 pair per iteration (the same time stamp; the features of a tracker on each
//                     camera): ORB description of both images and matching with RANSAC; p50 / p95 in ms.
//
// Data: $COOPNAV_DATA_DIR/euroc_micro, else <source>/../shared/data/euroc_micro. Skipped with a message if absent.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "coopnav/datasets/euroc.hpp"
#include "coopnav/frontend/cross_matcher.hpp"
#include "coopnav/frontend/feature_tracker.hpp"

namespace fs = std::filesystem;
using namespace coopnav;

namespace {

fs::path data_root() {
  const char* env = std::getenv("COOPNAV_DATA_DIR");
  if (env && *env) return env;
  return (fs::path(COOPNAV_SOURCE_DIR) / ".." / "shared" / "data").lexically_normal();
}

struct Clip {
  bool ok = false;
  std::string why;
  frontend::Camera cam[2];
  std::vector<cv::Mat> images[2];
};

const Clip& clip() {
  static const Clip c = [] {
    Clip c;
    const fs::path root = data_root() / "euroc_micro" / "mav0";
    if (!fs::is_directory(root)) {
      c.why = "EuRoC clip " + root.string() + " is absent";
      return c;
    }
    datasets::EurocOptions opt;
    opt.skip_missing_images = true;
    const auto seq = datasets::read_euroc(root.string(), opt);
    for (int k = 0; k < 2; ++k) {
      c.cam[k] = frontend::camera_of(seq.cameras[static_cast<std::size_t>(k)].calib);
      for (const auto& im : seq.cameras[static_cast<std::size_t>(k)].images) {
        c.images[k].push_back(cv::imread(im.path, cv::IMREAD_GRAYSCALE));
      }
    }
    c.ok = true;
    return c;
  }();
  return c;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
  return v[std::min(k, v.size() - 1)];
}

/// The clip's frames panned by 3.1 px right and 1.3 px down per frame (reflected at the border): the clip itself is
/// stationary, so this is what makes features leave the image and extraction run on every frame.
const std::vector<cv::Mat>& panned() {
  static const std::vector<cv::Mat> p = [] {
    std::vector<cv::Mat> out;
    for (std::size_t k = 0; k < clip().images[0].size(); ++k) {
      const cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 0, 3.1 * static_cast<double>(k), 0, 1, 1.3 * static_cast<double>(k));
      cv::Mat im;
      cv::warpAffine(clip().images[0][k], im, m, clip().images[0][k].size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
      out.push_back(im);
    }
    return out;
  }();
  return p;
}

void BM_TrackSequence(benchmark::State& state) {
  cv::setNumThreads(1);
  const Clip& c = clip();
  if (!c.ok) {
    state.SkipWithError(c.why.c_str());
    return;
  }
  const std::vector<cv::Mat>& images = state.range(0) ? panned() : c.images[0];
  std::vector<double> ext, trk, rej, tot;
  double features = 0.0, tracked = 0.0, extracted = 0.0, frames = 0.0;
  for (auto _ : state) {
    frontend::FeatureTracker tracker(c.cam[0]);
    for (const cv::Mat& im : images) {
      const frontend::FrameTracks f = tracker.track(im);
      ext.push_back(f.times.extraction_ms);
      trk.push_back(f.times.tracking_ms);
      rej.push_back(f.times.rejection_ms);
      tot.push_back(f.times.total_ms());
      features += static_cast<double>(f.features.size());
      tracked += f.tracked;
      extracted += f.extracted;
      frames += 1.0;
    }
  }
  state.counters["extract_p50_ms"] = percentile(ext, 0.5);
  state.counters["extract_p95_ms"] = percentile(ext, 0.95);
  state.counters["track_p50_ms"] = percentile(trk, 0.5);
  state.counters["track_p95_ms"] = percentile(trk, 0.95);
  state.counters["reject_p50_ms"] = percentile(rej, 0.5);
  state.counters["reject_p95_ms"] = percentile(rej, 0.95);
  state.counters["frame_p50_ms"] = percentile(tot, 0.5);
  state.counters["frame_p95_ms"] = percentile(tot, 0.95);
  state.counters["features"] = features / frames;
  state.counters["tracked"] = tracked / frames;
  state.counters["extracted"] = extracted / frames;
}
// Arg 0: the clip as recorded (a still camera); arg 1: panned.
BENCHMARK(BM_TrackSequence)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(5);

void BM_CrossMatch(benchmark::State& state) {
  cv::setNumThreads(1);
  const Clip& c = clip();
  if (!c.ok) {
    state.SkipWithError(c.why.c_str());
    return;
  }
  // The features each robot's tracker holds at each frame (not timed here).
  std::vector<std::vector<frontend::TrackedFeature>> feats[2];
  for (int k = 0; k < 2; ++k) {
    frontend::FeatureTracker tracker(c.cam[k]);
    for (const cv::Mat& im : c.images[k]) feats[k].push_back(tracker.track(im).features);
  }
  const frontend::CrossMatcher matcher;
  std::vector<double> desc, match, all;
  double matches = 0.0, candidates = 0.0, n = 0.0;
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t k = i++ % c.images[0].size();
    const frontend::CrossMatches m =
        matcher.match_images(c.images[0][k], c.cam[0], feats[0][k], c.images[1][k], c.cam[1], feats[1][k]);
    benchmark::DoNotOptimize(m.matches.data());
    desc.push_back(m.describe_ms);
    match.push_back(m.match_ms + m.ransac_ms);
    all.push_back(m.describe_ms + m.match_ms + m.ransac_ms);
    matches += static_cast<double>(m.matches.size());
    candidates += m.candidates;
    n += 1.0;
  }
  state.counters["describe2_p50_ms"] = percentile(desc, 0.5);
  state.counters["match_ransac_p50_ms"] = percentile(match, 0.5);
  state.counters["pair_p50_ms"] = percentile(all, 0.5);
  state.counters["pair_p95_ms"] = percentile(all, 0.95);
  state.counters["matches"] = matches / n;
  state.counters["candidates"] = candidates / n;
}
BENCHMARK(BM_CrossMatch)->Unit(benchmark::kMillisecond)->Iterations(190);

}  // namespace

BENCHMARK_MAIN();
