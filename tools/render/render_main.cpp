// coopnav-render: renders frames of a simulated robot (coopnav/render) as PNG, with the truth of each frame as
// CSV beside it, and prints the time per frame.
//   coopnav-render --trajectory ../shared/data/trajectories/udel_gore.txt --duration 10 --every 20 --out /tmp/r
//   coopnav-render --trajectory ../shared/data/trajectories/dataset-room1_512_16.txt --camera equidistant ...
//   coopnav-render --trajectory ... --duration 60 --every 0     (render every frame, write nothing: timing)
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "coopnav/render/sim_render.hpp"

using namespace coopnav;

namespace {

const char* visibility_name(render::Visibility v) {
  switch (v) {
    case render::Visibility::kVisible: return "visible";
    case render::Visibility::kPartlyOccluded: return "partly_occluded";
    case render::Visibility::kOccluded: return "occluded";
  }
  return "?";
}

void write_truth(const std::string& path, const render::RenderedFrame& f) {
  std::FILE* out = std::fopen(path.c_str(), "w");
  if (!out) throw std::runtime_error("cannot write " + path);
  std::fprintf(out, "# frame %zu t_cam %.17g\n# id,x,y,depth,radius_px,visible_fraction,visibility,observed\n",
               f.index, f.t_cam);
  for (std::size_t i = 0; i < f.points.size(); ++i) {
    const auto& p = f.points[i];
    std::fprintf(out, "%zu,%.17g,%.17g,%.17g,%.6g,%.6g,%s,%d\n", p.id, p.pixel.x(), p.pixel.y(), p.depth,
                 p.radius_px, p.visible_fraction, visibility_name(p.visibility), f.observed[i] ? 1 : 0);
  }
  std::fclose(out);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Render frames of the VIO simulator as PNG with per-point truth"};
  std::string traj, out_dir, camera = "radtan";
  double duration = 10.0, noise = 0.0, patch_px = 20.0;
  int every = 10;
  std::uint64_t texture_seed = 1, map_seed = 7;
  app.add_option("--trajectory", traj, "TUM ground truth")->required();
  app.add_option("--duration", duration, "seconds of simulation");
  app.add_option("--every", every, "write every N-th frame (0: write none, render all for timing)");
  app.add_option("--out", out_dir, "output directory (PNG + CSV per written frame)");
  app.add_option("--camera", camera, "radtan (EuRoC cam0, 752x480) or equidistant (TUM VI cam0, 512x512)")
      ->check(CLI::IsMember({"radtan", "equidistant"}));
  app.add_option("--noise", noise, "pixel noise sigma, grey levels");
  app.add_option("--patch-px", patch_px, "disk diameter in px at 6.5 m on the optical axis");
  app.add_option("--texture-seed", texture_seed, "seed of the textures");
  app.add_option("--map-seed", map_seed, "seed of the simulator's map");
  CLI11_PARSE(app, argc, argv);
  if (every > 0 && out_dir.empty()) {
    std::fprintf(stderr, "--out is required unless --every 0\n");
    return 2;
  }

  vio_sim::VioSimConfig cfg;
  cfg.trajectory_path = traj;
  cfg.duration = duration;
  cfg.pixel_sigma = 0.0;
  cfg.map_seed = map_seed;
  if (camera == "equidistant") {
    // TUM VI cam0 (the camera of the TUM VI room sequences).
    cfg.camera.model = vio::DistortionModel::kEquidistant;
    cfg.camera.zeta << 190.97847715128717, 190.9733070521226, 254.93170605935475, 256.8974428996504,
        0.0034823894022493434, 0.0007150348452162257, -0.0020532361418706202, 0.00020293673591811182;
    cfg.camera.width = cfg.camera.height = 512;
  }
  const vio_sim::VioSimulator sim(cfg);
  render::RenderOptions opt;
  opt.noise_sigma = noise;
  opt.patch_px = patch_px;
  opt.texture_seed = texture_seed;
  const render::SimRenderer renderer(sim, opt);
  if (!out_dir.empty()) std::filesystem::create_directories(out_dir);

  const std::size_t n = sim.frames().size();
  double total_ms = 0.0;
  std::size_t points = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (every > 0 && k % static_cast<std::size_t>(every) != 0) continue;
    const auto t0 = std::chrono::steady_clock::now();
    const render::RenderedFrame f = renderer.render(k);
    total_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    points += f.points.size();
    if (every > 0) {
      char name[64];
      std::snprintf(name, sizeof name, "frame_%05zu", k);
      const std::string base = (std::filesystem::path(out_dir) / name).string();
      cv::imwrite(base + ".png", f.image);
      write_truth(base + ".csv", f);
    }
    if (k % 100 == 0) std::fprintf(stderr, "\rframe %zu / %zu", k, n);
  }
  const std::size_t rendered = every > 0 ? (n + static_cast<std::size_t>(every) - 1) / static_cast<std::size_t>(every) : n;
  std::fprintf(stderr, "\n");
  std::printf("%zu frames rendered (%dx%d, %s), %.2f ms per frame, %.0f points in view per frame, patch %.3f m, "
              "map %zu points\n",
              rendered, cfg.camera.width, cfg.camera.height, camera.c_str(), total_ms / static_cast<double>(rendered),
              static_cast<double>(points) / static_cast<double>(rendered), renderer.renderer().patch_size(),
              sim.num_map_points());
  return 0;
}
