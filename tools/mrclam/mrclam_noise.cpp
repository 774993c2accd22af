// coopnav-mrclam-noise: estimates the noise of an MRCLAM dataset against its ground truth
// (method: coopnav/datasets/mrclam_noise.hpp), prints it, and writes the replay's config
// (schema: coopnav/datasets/mrclam_config.hpp), recording the values and how they were found.
//
//   coopnav-mrclam-noise --data ../shared/data/mrclam/MRCLAM_Dataset6 --out configs/mrclam/dataset6.yaml
//
// --validate (or --train / --test): validation on unseen data (noise_fit.hpp). The data are split in time (default:
// the replay's default window, first half / second half); every noise model of --models is estimated and fitted on
// the training part only, then every algorithm runs on the training part and on the held-out part, with landmarks
// and robots only, and the tables are printed (and written to --report). The config is written only if --out is
// given explicitly.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <optional>
#include <sstream>
#include <vector>

#include "coopnav/datasets/mrclam.hpp"
#include "coopnav/datasets/mrclam_config.hpp"
#include "coopnav/datasets/mrclam_noise.hpp"
#include "coopnav/datasets/mrclam_validation.hpp"
#include "coopnav/datasets/noise_fit.hpp"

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

std::string figures_line(const AlgorithmFigures& f) {
  char buf[200];
  std::snprintf(buf, sizeof buf, "pos <= %.3f m, heading <= %.1f deg, ANEES %.3g..%.3g, gated %ld", f.max_position_rmse(),
                f.max_heading_rmse_deg(), f.min_anees(), f.max_anees(), f.gate_rejections);
  return buf;
}

int run_validation(const Dataset& d, const NoiseEstimationOptions& o, const MrclamOptions& replay,
                   const std::string& train_text, const std::string& test_text,
                   const std::vector<std::string>& model_names, const std::vector<std::string>& algorithm_names,
                   const std::string& baseline_path, const std::string& report_path,
                   const std::function<double(double, double)>& delay_on) {
  TimeSplit split = default_split(d, replay);
  const TimeWindow data{split.train.start, split.test.end};
  if (!train_text.empty()) split.train = parse_time_window(train_text, "--train");
  if (!test_text.empty()) split.test = parse_time_window(test_text, "--test");
  validate_split(split, data);
  // The odometry delay, like the noise, from the training part only.
  const double delay = delay_on(split.train.start, split.train.end);
  NoiseEstimationOptions o_train = o;
  o_train.odometry_delay = delay;
  MrclamOptions replay_train = replay;
  replay_train.odometry_delay = delay;
  std::vector<NoiseModelKind> kinds;
  for (const auto& m : model_names) kinds.push_back(parse_noise_model(m, "--models"));
  std::vector<coopnav::protocol::Algorithm> algorithms;
  for (const auto& a : algorithm_names) {
    try {
      algorithms.push_back(coopnav::protocol::algorithm(a));
    } catch (const std::exception& e) {
      throw std::invalid_argument("--algorithms: " + std::string(e.what()));
    }
  }
  const auto bounds = coopnav::eval::anees_bounds(3, 1);
  std::ostringstream md;
  md << "Split: train " << g(split.train.start, 5) << " .. " << g(split.train.end, 5) << " s, test "
     << g(split.test.start, 5) << " .. " << g(split.test.end, 5) << " s (from the time origin). Cells: position RMSE / "
     << "heading RMSE / ANEES (3 dof; 95 % bounds of one run [" << g(bounds.lower, 3) << ", " << g(bounds.upper, 3)
     << "]). `gated`: chi-square rejections, all robots.\n\n";
  std::printf("\n%s", md.str().c_str());
  struct Summary {
    std::string model, part, readings;
    AlgorithmFigures f;
  };
  std::vector<Summary> summary;
  auto evaluate = [&](const std::string& name, const MrclamOptions& base, const MrclamNoise& noise,
                      double gate_probability) {
    for (bool landmarks : {true, false}) {
      for (int part = 0; part < 2; ++part) {
        MrclamOptions opt = options_for(base, part == 0 ? split.train : split.test);
        opt.noise = noise;
        opt.gate.probability = gate_probability;
        opt.with_landmarks = landmarks;
        const auto in = mrclam_run_input(d, opt);
        const auto figures = evaluate_algorithms(in, algorithms);
        std::ostringstream t;
        t << "**" << name << ", " << (landmarks ? "with landmarks" : "robots only") << ", "
          << (part == 0 ? "train" : "test (held out)") << "**\n\n" << markdown_table(figures) << "\n";
        std::printf("%s", t.str().c_str());
        std::fflush(stdout);
        md << t.str();
        for (const auto& f : figures) {
          summary.push_back({name, part == 0 ? "train" : "test", landmarks ? "landmarks" : "robots only", f});
        }
      }
    }
  };
  if (!baseline_path.empty()) {
    const auto cfg = load_mrclam_config(baseline_path);
    evaluate("baseline " + baseline_path + " (estimated on the whole run)", cfg.options, cfg.options.noise,
             cfg.options.gate.probability);
  }
  for (NoiseModelKind k : kinds) {
    const auto t0 = std::chrono::steady_clock::now();
    const NoiseModel m = fit_noise_model(d, split.train, k, replay_train, o_train);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::ostringstream h;
    h << "### model " << to_string(k) << " (fitted on the training part in " << g(wall, 3) << " s): sigma_v = sqrt("
      << g(m.noise.odometry.v_abs, 4) << "^2 + (" << g(m.noise.odometry.v_fraction, 4) << " |v|)^2) m/s, sigma_w = sqrt("
      << g(m.noise.odometry.omega_abs * kDeg, 4) << "^2 + (" << g(m.noise.odometry.omega_fraction, 4)
      << " |w|)^2) deg/s, range " << g(m.noise.range_sigma, 4) << " m, bearing " << g(m.noise.bearing_sigma * kDeg, 4)
      << " deg, gate probability " << g(m.gate_probability, 4);
    if (k == NoiseModelKind::kNis || k == NoiseModelKind::kNees || k == NoiseModelKind::kInflate ||
        k == NoiseModelKind::kInflateKeptGate) {
      h << "; c = " << g(m.scale, 4) << " (" << m.fit.evaluations.size() << " runs, statistic "
        << g(m.fit.evaluations.back().second, 4) << " vs target " << g(m.fit.target, 4)
        << (m.fit.bracketed ? "" : ", NOT bracketed") << ")";
    }
    if (k == NoiseModelKind::kWindow) {
      h << "; W = " << g(m.window_s) << " s (NIS by W:";
      for (const auto& [W, nis] : m.nis_by_window) h << " " << g(W) << ": " << g(nis, 4);
      h << "; target " << g(m.nis_target, 4) << ")";
    }
    h << "\n\n";
    std::printf("%s", h.str().c_str());
    md << h.str();
    evaluate(std::string("model ") + to_string(k) + ", odometry delay " + g(delay) + " s", replay_train, m.noise,
             m.gate_probability);
  }
  std::ostringstream s;
  s << "### summary (worst robot per cell)\n\n| model | readings | part | algorithm | figures |\n|---|---|---|---|---|\n";
  for (const auto& x : summary) {
    s << "| " << x.model << " | " << x.readings << " | " << x.part << " | " << x.f.algorithm << " | "
      << figures_line(x.f) << " |\n";
  }
  std::printf("\n%s", s.str().c_str());
  md << s.str();
  if (!report_path.empty()) {
    std::ofstream f(report_path);
    f << md.str();
    if (!f) throw std::runtime_error("cannot write " + report_path);
    std::printf("wrote %s\n", report_path.c_str());
  }
  return 0;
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
  std::string model_name = "inflate", train_text, test_text, report_path, baseline_path;
  std::string delay_text = "0";  // 'auto' measured worse on the held-out half with inflate (docs/MRCLAM.md)
  app.add_option("--odometry-delay", delay_text,
                 "s from an odometry stamp to the motion it commands: a number, or 'auto' (estimated from the ground "
                 "truth of the fit window, the training part with --validate)")
      ->capture_default_str();
  std::vector<std::string> model_names{"white", "window", "nis", "nees", "inflate_kept_gate", "inflate"};
  std::vector<std::string> algorithm_names{"dead_reckoning", "centralized", "imdcl", "ci", "naive"};
  bool validate = false;
  app.add_option("--model", model_name, "noise model written: white, window, nis, nees, inflate or inflate_kept_gate (noise_fit.hpp)")
      ->capture_default_str();
  auto* out_opt = app.get_option("--out");
  app.add_flag("--validate", validate, "train on one part of the data, evaluate every algorithm on both parts");
  app.add_option("--train", train_text, "training part START,END (s from the time origin; default: first half)");
  app.add_option("--test", test_text, "held-out part START,END (s; default: second half of the default window)");
  app.add_option("--models", model_names, "noise models compared by --validate")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--algorithms", algorithm_names, "algorithms run by --validate")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--baseline", baseline_path, "--validate: also evaluate this config as it is (e.g. the committed one)");
  app.add_option("--report", report_path, "--validate: write the tables (markdown) to this file");
  CLI11_PARSE(app, argc, argv);
  if (!train_text.empty() || !test_text.empty()) validate = true;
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
    MrclamOptions replay;  // the options the config writes (below)
    replay.gate.probability = gate_probability;
    replay.dt = o.dt;
    std::optional<double> fixed_delay;  // empty: estimated on the fit window
    if (delay_text != "auto") {
      try {
        std::size_t used = 0;
        fixed_delay = std::stod(delay_text, &used);
        if (used != delay_text.size() || !std::isfinite(*fixed_delay) || *fixed_delay < 0.0 || *fixed_delay > 5.0)
          throw std::invalid_argument("");
      } catch (const std::exception&) {
        throw std::invalid_argument("--odometry-delay: expected 'auto' or a number of seconds in [0, 5], got '" +
                                    delay_text + "'");
      }
    }
    const auto delay_on = [&](double a, double b) {
      if (fixed_delay) return *fixed_delay;
      const auto e = estimate_odometry_delay(d, a, b);
      std::printf("odometry delay estimated on %.2f .. %.2f s: %.2f s (omega error RMS %.2f deg/s, %.2f at 0 s; %ld "
                  "windows)\n", a, b, e.delay, e.rms_at(e.delay) * kDeg,
                  e.rms.front().second * kDeg, e.windows);
      return e.delay;
    };
    const NoiseModelKind kind = parse_noise_model(model_name, "--model");
    if (validate) {
      const int rc = run_validation(d, o, replay, train_text, test_text, model_names, algorithm_names, baseline_path,
                                    report_path, delay_on);
      if (rc != 0 || out_opt->count() == 0) return rc;
    }
    if (!fixed_delay) {  // estimated on the report's window (where the data are), which needs one report first
      const NoiseReport whole = estimate_mrclam_noise(d, o);
      o.odometry_delay = delay_on(whole.start, whole.end);
    } else {
      o.odometry_delay = *fixed_delay;
    }
    replay.odometry_delay = o.odometry_delay;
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

    const NoiseModel model = fit_noise_model(d, {r.start, r.end}, kind, replay, o);
    const TimeSplit halves = default_split(d, replay);
    const TimeWindow fit_window{std::max(r.start, halves.train.start), std::min(r.end, halves.test.end)};
    const MrclamNoise n = model.noise;
    if (!model.fit.evaluations.empty()) {
      std::printf("\nModel %s: odometry sigma scale c = %.4f (statistic %.4f, target %.4f; %zu runs of the centralized "
                  "EKF)\n", to_string(kind), model.scale, model.fit.evaluations.back().second, model.fit.target,
                  model.fit.evaluations.size());
    } else if (kind == NoiseModelKind::kWindow) {
      std::printf("\nModel window: W = %g s (NIS by W:", model.window_s);
      for (const auto& [W, nis] : model.nis_by_window) std::printf(" %g s %.3f", W, nis);
      std::printf("; target %.3f)\n", model.nis_target);
    }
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
      << "  model: " << to_string(kind) << "   # noise_fit.hpp\n"
      << "  fit_window: {start: " << g(fit_window.start) << ", end: " << g(fit_window.end)
      << "}   # s: the replay window of the fit's runs (where every robot has odometry and truth)\n"
      << "  method: >-\n"
      << "    " << model.method << "\n"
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
      << "  compensate_observer_motion: true\n"
      << "  odometry_delay_s: " << g(replay.odometry_delay) << "   # estimate_odometry_delay (mrclam_run.hpp)\n"
      << "  initial_sigma: {x: 0.02, y: 0.02, heading_deg: 1.0}\n"
      << "  gate:\n"
      << "    enabled: true\n"
      << "    probability: " << g(model.gate_probability, 10)
      << (model.gate_probability != gate_probability
              ? "   # --gate " + g(gate_probability) + " with its chi2_2 threshold / c^2 (noise_fit.hpp, inflate_kept_gate)"
              : std::string())
      << "\n"
      << "    # A robot whose own readings have all been rejected for after_s (and at least min_rejections of them) gets\n"
      << "    # extra process noise on its own pose, sized so that the last rejected reading would look typical, at most\n"
      << "    # these sigmas (estimation/common.hpp, GateRecoveryOptions).\n"
      << "    recovery: {enabled: true, after_s: 5, min_rejections: 10, position_sigma_max: 1.0, heading_sigma_max_deg: 90}\n"
      << "  ci: {weight: optimize, criterion: trace, relative_update: per_robot}\n"
      << "estimates:   # what was measured (informational; odometry at W, in m/s and deg/s)\n"
      << "  odometry_window_s: " << g(o.window) << "\n"
      << "  sigma_scale: " << g(model.scale) << "   # c of the model (1: as estimated at W)\n"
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
    if (!model.fit.evaluations.empty()) {
      y << "  scale_fit:   # (c, statistic) of every run of the centralized EKF in the search\n";
      for (const auto& [c, v] : model.fit.evaluations) y << "    - [" << g(c) << ", " << g(v) << "]\n";
    }
    if (!model.nis_by_window.empty()) {
      y << "  nis_by_window:   # W: centralized mean NIS of accepted readings (target " << g(model.nis_target) << ")\n";
      for (const auto& [W, v] : model.nis_by_window) y << "    \"" << g(W) << "\": " << g(v) << "\n";
    }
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
