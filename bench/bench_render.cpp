// Cost of the image renderer of the VIO simulator (common/render, docs/RENDER.md): one 752x480 frame of the
// EuRoC-like default camera on the udel_gore trajectory, pixel noise 2 grey levels, one thread.
//   BM_RenderFrame/<seconds>  frames of the first <seconds> s (3 s: ~220 points in view; 60 s: ~500), one frame
//                             per iteration, cycling through the sequence; counter points_in_view per frame.
//   BM_RendererSetup          SimRenderer construction (the ray table of the camera, the disks' normals).
// Data: $COOPNAV_DATA_DIR/trajectories/udel_gore.txt, else <source>/../shared/data. Skipped with a message if absent.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "coopnav/render/sim_render.hpp"
#include "coopnav/vio_sim/vio_simulator.hpp"

namespace fs = std::filesystem;
using namespace coopnav;

namespace {

fs::path trajectory() {
  const char* env = std::getenv("COOPNAV_DATA_DIR");
  const fs::path root = env && *env ? fs::path(env) : (fs::path(COOPNAV_SOURCE_DIR) / ".." / "shared" / "data");
  return (root / "trajectories" / "udel_gore.txt").lexically_normal();
}

std::unique_ptr<vio_sim::VioSimulator> simulator(double seconds) {
  vio_sim::VioSimConfig cfg;
  cfg.trajectory_path = trajectory().string();
  cfg.duration = seconds;
  return std::make_unique<vio_sim::VioSimulator>(cfg);
}

render::RenderOptions options() {
  render::RenderOptions opt;
  opt.noise_sigma = 2.0;
  return opt;
}

void BM_RenderFrame(benchmark::State& state) {
  if (!fs::is_regular_file(trajectory())) {
    state.SkipWithError(("trajectory " + trajectory().string() + " is absent").c_str());
    return;
  }
  cv::setNumThreads(1);
  const auto sim = simulator(static_cast<double>(state.range(0)));
  const render::SimRenderer renderer(*sim, options());
  const std::size_t frames = sim->frames().size();
  std::size_t k = 0, points = 0, rendered = 0;
  for (auto _ : state) {
    const render::RenderedFrame f = renderer.render(k);
    benchmark::DoNotOptimize(f);
    points += f.points.size();
    ++rendered;
    k = (k + 1) % frames;
  }
  state.counters["points_in_view"] = static_cast<double>(points) / static_cast<double>(rendered);
}
BENCHMARK(BM_RenderFrame)->Arg(3)->Arg(60)->Unit(benchmark::kMillisecond);

void BM_RendererSetup(benchmark::State& state) {
  if (!fs::is_regular_file(trajectory())) {
    state.SkipWithError(("trajectory " + trajectory().string() + " is absent").c_str());
    return;
  }
  cv::setNumThreads(1);
  const auto sim = simulator(3.0);
  for (auto _ : state) {
    const render::SimRenderer renderer(*sim, options());
    benchmark::DoNotOptimize(renderer.normals().data());
  }
}
BENCHMARK(BM_RendererSetup)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
