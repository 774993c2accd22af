// coopnav-mrclam-noise: estimates the noise of an MRCLAM dataset against its ground truth
// (method: coopnav/datasets/mrclam_noise.hpp), prints it, and writes the replay's config
// (schema: coopnav/datasets/mrclam_config.hpp), recording the values and how they were found.
//
//   coopnav-mrclam-noise --data ../shared/data/mrclam/MRCLAM_Dataset6 --out configs/mrclam/dataset6.yaml
#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "coopnav/datasets/mrclam.hpp"
#include "coopnav/datasets/mrclam_config.hpp"
#include "coopnav/datasets/mrclam_noise.hpp"

using namespace coopnav::datasets;

namespace {

constexpr double kDeg = 180.0 / 3.14159265358979323846;

std::string g(double v, int digits = 6) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

std::string stats_yaml(const RobustStats& s, double scale, const std::string& indent) {
  std::ostringstream y;
  y << indent << "n: " << s.n << "\n"
    << indent << "median: " << g(s.median * scale) << "\n"
    << indent << "mad_sigma: " << g(s.sigma * scale) << "\n"
    << indent << "inlier_std: " << g(s.inlier_std * scale) << "\n"
    << indent << "outlier_fraction: " << g(s.outlier_fraction, 4) << "\n";
  return y.str();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Estimates MRCLAM odometry, range and bearing noise from the ground truth and writes the replay config"};
  std::string data_dir, out_path = "configs/mrclam/dataset6.yaml";
  NoiseEstimationOptions o;
  double start = -1.0, duration = -1.0;
  double gate_probability = 0.997;
  app.add_option("--data", data_dir, "dataset directory (Barcodes.dat, RobotN_*.dat, ...)")->required();
  app.add_option("--out", out_path, "config file to write (empty: do not write)")->capture_default_str();
  app.add_option("--start", start, "window start, s from the time origin (default: the whole data)");
  app.add_option("--duration", duration, "window length, s (default: to the end)");
  app.add_option("--window", o.window, "W: averaging window for the odometry errors, s")->capture_default_str();
  app.add_option("--dt", o.dt, "replay step the odometry sigmas are scaled to, s")->capture_default_str();
  app.add_option("--outlier-k", o.outlier_k, "outliers: beyond this many robust sigmas")->capture_default_str();
  app.add_option("--gate", gate_probability, "chi-square gate probability written to the config")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (start >= 0.0) o.start = start;
  if (duration > 0.0) o.duration = duration;
  if (!(o.window > 0.0) || !(o.dt > 0.0)) {
    std::cerr << "error: --window and --dt must be > 0\n";
    return 2;
  }

  std::string command = std::filesystem::path(argv[0]).filename().string();
  for (int i = 1; i < argc; ++i) command += " " + std::string(argv[i]);
  try {
    const auto t0 = std::chrono::steady_clock::now();
    const Dataset d = read_mrclam(data_dir);
    const auto t1 = std::chrono::steady_clock::now();
    std::printf("read %s: %zu robots, %zu landmarks, %zu measurements kept, %ld ignored (barcode not in Barcodes.dat) "
                "in %.2f s\n",
                data_dir.c_str(), d.robots.size(), d.landmarks.size(), d.measurement_count(), d.ignored_measurements(),
                std::chrono::duration<double>(t1 - t0).count());
    const NoiseReport r = estimate_mrclam_noise(d, o);
    std::printf("window: %.3f .. %.3f s from the time origin %.3f (Unix s)\n\n", r.start, r.end, d.time_origin());

    std::printf("Odometry error (odometry - differentiated ground truth), robust sigma = 1.4826 MAD\n");
    std::printf("  %-6s %10s %12s %12s %14s %14s\n", "W [s]", "", "sigma_v@W", "sigma_w@W", "sigma_v@dt", "sigma_w@dt");
    for (const auto& [W, s] : r.odometry.sigma_at_window) {
      const auto& sd = r.odometry.sigma_at_dt.at(W);
      std::printf("  %-6g %10s %10.4f m/s %8.3f deg/s %10.4f m/s %8.3f deg/s\n", W, "", s.first, s.second * kDeg,
                  sd.first, sd.second * kDeg);
    }
    std::printf("\nAt W = %g s (%ld windows), per robot and pooled:\n", o.window, r.odometry.windows);
    std::printf("  %-6s %9s %9s %9s %9s %8s | %9s %9s %9s %9s %8s\n", "robot", "v med", "v sigma", "v const", "v frac",
                "v outl", "w med", "w sigma", "w const", "w frac", "w outl");
    auto row = [&](const std::string& name, const OdometryNoiseReport& x) {
      std::printf("  %-6s %9.4f %9.4f %9.4f %9.3f %7.2f%% | %9.3f %9.3f %9.3f %9.3f %7.2f%%\n", name.c_str(),
                  x.v.median, x.v.sigma, x.v_fit.constant, x.v_fit.fraction, 100 * x.v.outlier_fraction,
                  x.omega.median * kDeg, x.omega.sigma * kDeg, x.omega_fit.constant * kDeg, x.omega_fit.fraction,
                  100 * x.omega.outlier_fraction);
    };
    for (const auto& [id, x] : r.odometry_by_robot) row(std::to_string(id), x);
    row("all", r.odometry);
    std::printf("  (v in m/s, w in deg/s; 'frac' = sigma as a fraction of |u| alone)\n");
    std::printf("  fit sigma(u) = sqrt(abs^2 + (fraction |u|)^2) at W: v abs %.4f m/s frac %.3f; w abs %.3f deg/s frac %.3f\n",
                r.odometry.v_fit.abs, r.odometry.v_fit.fit_fraction, r.odometry.omega_fit.abs * kDeg,
                r.odometry.omega_fit.fit_fraction);

    std::printf("\nRange / bearing residuals (reading - ground truth):\n");
    std::printf("  %-9s %7s %9s %9s %9s %9s %9s %9s %8s\n", "target", "n", "r med", "r sigma", "r std_in", "b med",
                "b sigma", "b std_in", "outliers");
    auto mrow = [&](const char* name, const MeasurementNoiseReport& m) {
      std::printf("  %-9s %7ld %9.4f %9.4f %9.4f %9.3f %9.3f %9.3f %7.2f%%\n", name, m.n, m.range.median,
                  m.range.sigma, m.range.inlier_std, m.bearing.median * kDeg, m.bearing.sigma * kDeg,
                  m.bearing.inlier_std * kDeg, 100 * m.outlier_fraction);
    };
    mrow("landmarks", r.landmarks);
    mrow("robots", r.robots);
    mrow("all", r.all);
    std::printf("  (range in m, bearing in deg; outliers: beyond %g robust sigma in range or bearing)\n", o.outlier_k);

    MrclamNoise n = r.recommended;
    // Q must stay positive definite when the robot stands still.
    n.odometry.v_abs = std::max(n.odometry.v_abs, 1e-3);
    n.odometry.omega_abs = std::max(n.odometry.omega_abs, 1e-3);
    std::printf("\nFor the replay at dt = %g s: sigma_v = sqrt(%.4f^2 + (%.3f |v|)^2) m/s, "
                "sigma_w = sqrt(%.3f^2 + (%.3f |w|)^2) deg/s, sigma_range %.4f m, sigma_bearing %.3f deg\n",
                o.dt, n.odometry.v_abs, n.odometry.v_fraction, n.odometry.omega_abs * kDeg, n.odometry.omega_fraction,
                n.range_sigma, n.bearing_sigma * kDeg);

    if (out_path.empty()) return 0;
    const std::time_t now = std::time(nullptr);
    char date[64];
    std::strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
    std::ostringstream y;
    y << "# MRCLAM replay configuration: noise estimated from the ground truth by coopnav-mrclam-noise\n"
      << "# (method: common/datasets/include/coopnav/datasets/mrclam_noise.hpp; schema: mrclam_config.hpp).\n"
      << "dataset: " << std::filesystem::path(data_dir).filename().string() << "\n"
      << "provenance:\n"
      << "  command: \"" << command << "\"\n"
      << "  date: \"" << date << "\"\n"
      << "  window: {start: " << g(r.start) << ", end: " << g(r.end) << "}   # s from the time origin "
      << g(d.time_origin(), 13) << " (Unix s)\n"
      << "  method: >-\n"
      << "    odometry: time-averaged readings minus differentiated ground truth over windows of W = " << g(o.window)
      << " s, robust sigma (1.4826 MAD) fitted as sqrt(abs^2 + (fraction |u|)^2) over bins of |u|,\n"
      << "    scaled to the white per-step sigma at dt = " << g(o.dt) << " s by sqrt(W/dt);\n"
      << "    range/bearing: residuals against ground truth (landmarks and robots), standard deviation of the inliers\n"
      << "    (within " << g(o.outlier_k) << " robust sigma of the median).\n"
      << "noise:\n"
      << "  odometry:\n"
      << "    v_abs: " << g(n.odometry.v_abs) << "            # m/s\n"
      << "    v_fraction: " << g(n.odometry.v_fraction) << "\n"
      << "    omega_abs_deg: " << g(n.odometry.omega_abs * kDeg) << "    # deg/s\n"
      << "    omega_fraction: " << g(n.odometry.omega_fraction) << "\n"
      << "  range: " << g(n.range_sigma) << "               # m\n"
      << "  bearing_deg: " << g(n.bearing_sigma * kDeg) << "\n"
      << "replay:\n"
      << "  dt: " << g(o.dt) << "\n"
      << "  with_landmarks: true\n"
      << "  robot_to_robot: true\n"
      << "  initial_sigma: {x: 0.02, y: 0.02, heading_deg: 1.0}\n"
      << "  gate:\n"
      << "    enabled: true\n"
      << "    probability: " << g(gate_probability) << "\n"
      << "    # A robot whose own readings have all been rejected for after_s (and at least min_rejections of them) gets\n"
      << "    # extra process noise on its own pose, sized so that the last rejected reading would look typical, at most\n"
      << "    # these sigmas (estimation/common.hpp, GateRecoveryOptions).\n"
      << "    recovery: {enabled: true, after_s: 5, min_rejections: 10, position_sigma_max: 1.0, heading_sigma_max_deg: 90}\n"
      << "  ci: {weight: optimize, criterion: trace, relative_update: per_robot}\n"
      << "estimates:   # what was measured (informational; odometry at W, in m/s and deg/s)\n"
      << "  odometry_window_s: " << g(o.window) << "\n"
      << "  odometry_windows: " << r.odometry.windows << "\n"
      << "  v_error:\n" << stats_yaml(r.odometry.v, 1.0, "    ")
      << "  omega_error_deg:\n" << stats_yaml(r.odometry.omega, kDeg, "    ")
      << "  v_sigma_constant: " << g(r.odometry.v_fit.constant) << "\n"
      << "  v_sigma_fraction_of_speed: " << g(r.odometry.v_fit.fraction) << "\n"
      << "  omega_sigma_constant_deg: " << g(r.odometry.omega_fit.constant * kDeg) << "\n"
      << "  omega_sigma_fraction_of_rate: " << g(r.odometry.omega_fit.fraction) << "\n"
      << "  sigma_by_window:   # W: [sigma_v, sigma_omega_deg] at W, and scaled to dt\n";
    for (const auto& [W, s] : r.odometry.sigma_at_window) {
      const auto& sd = r.odometry.sigma_at_dt.at(W);
      y << "    \"" << g(W) << "\": {at_window: [" << g(s.first) << ", " << g(s.second * kDeg) << "], at_dt: ["
        << g(sd.first) << ", " << g(sd.second * kDeg) << "]}\n";
    }
    y << "  range_landmarks:\n" << stats_yaml(r.landmarks.range, 1.0, "    ")
      << "  bearing_landmarks_deg:\n" << stats_yaml(r.landmarks.bearing, kDeg, "    ")
      << "  range_robots:\n" << stats_yaml(r.robots.range, 1.0, "    ")
      << "  bearing_robots_deg:\n" << stats_yaml(r.robots.bearing, kDeg, "    ")
      << "  outlier_fraction_landmarks: " << g(r.landmarks.outlier_fraction, 4) << "\n"
      << "  outlier_fraction_robots: " << g(r.robots.outlier_fraction, 4) << "\n"
      << "  ignored_barcodes: " << d.ignored_measurements() << "\n";
    // Check that what we write loads.
    parse_mrclam_config(y.str(), out_path);
    const auto parent = std::filesystem::path(out_path).parent_path();
    if (!parent.empty()) std::filesystem::create_directories(parent);
    std::ofstream f(out_path);
    f << y.str();
    if (!f) throw std::runtime_error("cannot write " + out_path);
    std::printf("wrote %s\n", out_path.c_str());
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
