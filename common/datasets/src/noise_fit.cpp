// Time split, odometry noise scale and its fit (noise_fit.hpp).
#include "coopnav/datasets/noise_fit.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "coopnav/estimation/centralized_ekf.hpp"
#include "coopnav/eval/metrics.hpp"
#include "coopnav/models/measurement_models.hpp"
#include "coopnav/stats/chi_square.hpp"

namespace coopnav::datasets {

namespace {

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

}  // namespace

TimeWindow parse_time_window(const std::string& text, const std::string& option) {
  const auto comma = text.find(',');
  if (comma == std::string::npos || text.find(',', comma + 1) != std::string::npos) {
    throw std::invalid_argument(option + ": expected START,END in s, got '" + text + "'");
  }
  auto number = [&](const std::string& part, const char* what) {
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(part, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    while (used < part.size() && std::isspace(static_cast<unsigned char>(part[used]))) ++used;
    if (part.empty() || used != part.size()) {
      throw std::invalid_argument(option + ": " + what + " '" + part + "' is not a number");
    }
    if (!std::isfinite(v)) throw std::invalid_argument(option + ": " + what + " must be finite, got '" + part + "'");
    return v;
  };
  TimeWindow w{number(text.substr(0, comma), "START"), number(text.substr(comma + 1), "END")};
  if (!(w.end > w.start)) {
    throw std::invalid_argument(option + ": empty window, END " + fmt(w.end) + " <= START " + fmt(w.start));
  }
  return w;
}

void validate_split(const TimeSplit& split, const TimeWindow& data, const std::string& train_option,
                    const std::string& test_option) {
  auto check = [&](const TimeWindow& w, const std::string& option) {
    if (!std::isfinite(w.start) || !std::isfinite(w.end)) throw std::invalid_argument(option + ": not finite");
    if (!(w.end > w.start)) throw std::invalid_argument(option + ": empty window");
    if (w.start < data.start - 1e-9 || w.end > data.end + 1e-9) {
      throw std::invalid_argument(option + ": window " + fmt(w.start) + ".." + fmt(w.end) +
                                  " s is outside the data (" + fmt(data.start) + ".." + fmt(data.end) + " s)");
    }
  };
  check(split.train, train_option);
  check(split.test, test_option);
  const bool after = split.test.start >= split.train.end, before = split.test.end <= split.train.start;
  if (!after && !before) {
    throw std::invalid_argument(test_option + ": window " + fmt(split.test.start) + ".." + fmt(split.test.end) +
                                " s overlaps " + train_option + " " + fmt(split.train.start) + ".." +
                                fmt(split.train.end) + " s");
  }
}

TimeSplit default_split(const Dataset& dataset, const MrclamOptions& options) {
  MrclamOptions o = options;
  o.start.reset();
  o.duration.reset();
  const MrclamWindow w = mrclam_window(dataset, o);
  const double a = w.start, b = w.time_of(w.steps), m = 0.5 * (a + b);
  return {{a, m}, {m, b}};
}

MrclamOptions options_for(const MrclamOptions& base, const TimeWindow& window) {
  MrclamOptions o = base;
  o.start = window.start;
  o.duration = window.duration();
  return o;
}

void scale_odometry_noise(data::RunInput& input, double factor) {
  for (auto& s : input.steps) {
    for (auto& u : s.odometry) u.Q *= factor * factor;
  }
}

void scale_measurement_noise(data::RunInput& input, double factor) {
  for (auto& s : input.steps) {
    for (auto& z : s.measurements) z.R *= factor * factor;
  }
}

OdometryNoise scaled(const OdometryNoise& n, double factor) {
  OdometryNoise s = n;
  s.v_abs *= factor;
  s.v_fraction *= factor;
  s.omega_abs *= factor;
  s.omega_fraction *= factor;
  return s;
}

double truncated_chi2_mean(int dof, double probability) {
  const double g = stats::chi2_quantile(probability, dof);
  return dof * stats::chi2_cdf(g, dof + 2) / stats::chi2_cdf(g, dof);
}

Consistency centralized_consistency(const data::RunInput& input) {
  if (input.visual_inertial()) throw std::invalid_argument("centralized_consistency: a planar run input is needed");
  estimation::CentralizedEkf ekf(input.robots, 0, 0.0, input.team.gate);
  const std::vector<int> ids = ekf.robots();
  std::vector<eval::RunMetrics> metrics(ids.size());
  const bool with_truth = !input.truth.empty();
  Consistency c;
  if (with_truth) {  // step 0 counted, as in the tables (RobotTrack estimates start at step 0)
    for (std::size_t i = 0; i < ids.size(); ++i) {
      metrics[i].add(input.truth.at(ids[i]).at(0), ekf.x(ids[i]), ekf.P(ids[i]));
    }
  }
  double sum = 0.0, sum_l = 0.0, sum_r = 0.0;
  int dim = -1;
  for (const auto& step : input.steps) {
    for (int id : ids) {
      if (!input.in_team(id, step.step) && ekf.has_robot(id)) ekf.remove_robot(id);
    }
    for (const auto& u : step.odometry) {
      if (ekf.has_robot(u.robot)) ekf.propagate(u);
    }
    std::vector<estimation::MeasurementSample> zs = step.measurements;
    std::sort(zs.begin(), zs.end(), models::canonical_less);
    for (const auto& m : zs) {
      if (!ekf.has_robot(m.observer)) continue;
      const bool relative = models::is_relative(m.kind);
      if (relative && !ekf.has_robot(m.target)) continue;
      const auto model = models::make_measurement_model(m.kind, m.landmark_position);
      // (17) S_ab at the moment of the update, from the joint covariance blocks.
      const Eigen::VectorXd xa = ekf.x(m.observer);
      const Eigen::VectorXd xb = relative ? ekf.x(m.target) : xa;
      const estimation::Linearization lin = estimation::linearize(m, *model, xa, relative ? &xb : nullptr);
      Eigen::MatrixXd S = lin.Ht_b * (relative ? ekf.P(m.target) : ekf.P(m.observer)) * lin.Ht_b.transpose() + lin.R;
      if (relative) {
        const Eigen::MatrixXd Pab = ekf.cross_covariance(m.observer, m.target);
        S += lin.Ht_a * ekf.P(m.observer) * lin.Ht_a.transpose() - lin.Ht_a * Pab * lin.Ht_b.transpose() -
             lin.Ht_b * Pab.transpose() * lin.Ht_a.transpose();
      }
      const double nis = estimation::whiten(0.5 * (S + S.transpose()), lin.r).mahalanobis2;
      const int n = static_cast<int>(lin.r.size());
      if (dim < 0) dim = n;
      if (n != dim) throw std::invalid_argument("centralized_consistency: readings of different dimensions");
      if (ekf.update(m, *model)) {
        ++c.accepted;
        sum += nis;
        if (relative) {
          ++c.accepted_robot;
          sum_r += nis;
        } else {
          ++c.accepted_landmark;
          sum_l += nis;
        }
      } else {
        ++c.rejected;
      }
    }
    if (with_truth) {
      for (std::size_t i = 0; i < ids.size(); ++i) {
        if (!ekf.has_robot(ids[i])) continue;
        metrics[i].add(input.truth.at(ids[i]).at(static_cast<std::size_t>(step.step)), ekf.x(ids[i]), ekf.P(ids[i]));
      }
    }
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  c.mean_nis = c.accepted ? sum / static_cast<double>(c.accepted) : nan;
  c.mean_nis_landmark = c.accepted_landmark ? sum_l / static_cast<double>(c.accepted_landmark) : nan;
  c.mean_nis_robot = c.accepted_robot ? sum_r / static_cast<double>(c.accepted_robot) : nan;
  const estimation::GateOptions& gate = input.team.gate;
  const int n_z = dim > 0 ? dim : 2;
  c.nis_target = gate.enabled ? truncated_chi2_mean(n_z, gate.probability) : static_cast<double>(n_z);
  c.anees = nan;
  if (with_truth) {
    double s = 0.0;
    long n = 0;
    for (const auto& m : metrics) {
      if (m.count() == 0) continue;
      s += m.mean_nees();
      ++n;
      c.position_rmse.push_back(m.position_rmse());
    }
    if (n > 0) c.anees = s / static_cast<double>(n);
  }
  return c;
}

const char* to_string(FitTarget target) { return target == FitTarget::kNis ? "nis" : "nees"; }

FitTarget parse_fit_target(const std::string& text, const std::string& option) {
  if (text == "nis") return FitTarget::kNis;
  if (text == "nees") return FitTarget::kNees;
  throw std::invalid_argument(option + ": expected nis or nees, got '" + text + "'");
}

double statistic(const Consistency& c, FitTarget target) {
  return target == FitTarget::kNis ? c.mean_nis : c.anees;
}

ScaleFit fit_scale(const std::function<Consistency(double)>& run, const ScaleFitOptions& o) {
  if (!(o.min_scale > 0.0) || !(o.max_scale > o.min_scale) || !std::isfinite(o.max_scale)) {
    throw std::invalid_argument("fit_scale: need 0 < min_scale < max_scale < inf");
  }
  if (!(o.tolerance > 0.0)) throw std::invalid_argument("fit_scale: tolerance must be > 0");
  if (o.max_evaluations < 3) throw std::invalid_argument("fit_scale: max_evaluations must be >= 3");
  ScaleFit fit;
  // g(log c) = log statistic(c) - log target, decreasing in c.
  auto eval = [&](double c, Consistency* out) {
    Consistency k = run(c);
    const double s = statistic(k, o.target);
    if (fit.target == 0.0) fit.target = o.target == FitTarget::kNis ? k.nis_target : 3.0;
    if (!(s > 0.0) || !std::isfinite(s)) {
      throw std::runtime_error(std::string("fit_scale: the ") + to_string(o.target) +
                               " is not a positive number at c = " +
                               fmt(c) + (o.target == FitTarget::kNees ? " (is there ground truth?)" : ""));
    }
    fit.evaluations.emplace_back(c, s);
    *out = std::move(k);
    return std::log(s) - std::log(fit.target);
  };
  double a = std::log(o.min_scale), b = std::log(o.max_scale);
  Consistency ka, kb;
  double ga = eval(o.min_scale, &ka), gb = eval(o.max_scale, &kb);
  if (ga <= 0.0 || gb >= 0.0) {  // the target is outside the bracket: the nearer end
    fit.bracketed = false;
    const bool low = ga <= 0.0;
    fit.scale = low ? o.min_scale : o.max_scale;
    fit.at_scale = low ? ka : kb;
    return fit;
  }
  int side = 0;  // Illinois: halve the function value of an end kept twice
  for (int i = 2; i < o.max_evaluations; ++i) {
    const double x = (a * gb - b * ga) / (gb - ga);
    Consistency kx;
    const double gx = eval(std::exp(x), &kx);
    fit.scale = std::exp(x);
    fit.at_scale = kx;
    if (std::abs(gx) < o.tolerance) return fit;
    if (gx > 0.0) {  // statistic too large: the root is above x
      a = x;
      ga = gx;
      if (side == -1) gb *= 0.5;
      side = -1;
    } else {
      b = x;
      gb = gx;
      if (side == 1) ga *= 0.5;
      side = 1;
    }
  }
  return fit;
}

double gate_probability_kept(double probability, int dof, double c) {
  // Kept below 1 (c < 1 raises the threshold, and chi2_cdf rounds to 1 far in the tail).
  return std::min(stats::chi2_cdf(stats::chi2_quantile(probability, dof) / (c * c), dof), 1.0 - 1e-12);
}

ScaleFit fit_noise_scale(const data::RunInput& train, const ScaleFitOptions& options) {
  return fit_scale(
      [&](double c) {
        data::RunInput in = train;
        scale_odometry_noise(in, c);
        if (options.measurements) scale_measurement_noise(in, c);
        if (options.measurements && options.keep_gate) {
          in.team.gate.probability = gate_probability_kept(train.team.gate.probability, 2, c);
        }
        return centralized_consistency(in);
      },
      options);
}

const char* to_string(NoiseModelKind kind) {
  switch (kind) {
    case NoiseModelKind::kWhite: return "white";
    case NoiseModelKind::kWindow: return "window";
    case NoiseModelKind::kNis: return "nis";
    case NoiseModelKind::kNees: return "nees";
    case NoiseModelKind::kInflate: return "inflate";
    case NoiseModelKind::kInflateKeptGate: return "inflate_kept_gate";
  }
  return "?";
}

NoiseModelKind parse_noise_model(const std::string& text, const std::string& option) {
  for (auto k : {NoiseModelKind::kWhite, NoiseModelKind::kWindow, NoiseModelKind::kNis, NoiseModelKind::kNees,
                 NoiseModelKind::kInflate, NoiseModelKind::kInflateKeptGate}) {
    if (text == to_string(k)) return k;
  }
  throw std::invalid_argument(option + ": expected white, window, nis, nees, inflate or inflate_kept_gate, got '" +
                              text + "'");
}

namespace {

MrclamNoise floored(MrclamNoise n) {
  n.odometry.v_abs = std::max(n.odometry.v_abs, 1e-3);
  n.odometry.omega_abs = std::max(n.odometry.omega_abs, 1e-3);
  return n;
}

NoiseReport estimate_on(const Dataset& d, const TimeWindow& w, NoiseEstimationOptions o, double W) {
  o.start = w.start;
  o.duration = w.duration();
  o.window = W;
  return estimate_mrclam_noise(d, o);
}

std::string g(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

}  // namespace

NoiseModel fit_noise_model(const Dataset& dataset, const TimeWindow& window, NoiseModelKind kind,
                           const MrclamOptions& replay, const NoiseEstimationOptions& estimation,
                           const ScaleFitOptions& fit) {
  NoiseModel m;
  m.kind = kind;
  m.gate_probability = replay.gate.probability;
  m.report = estimate_on(dataset, window, estimation, estimation.window);
  m.noise = floored(m.report.recommended);
  m.window_s = estimation.window;
  const std::string white =
      "odometry: time-averaged readings minus differentiated ground truth over windows of W = " + g(estimation.window) +
      " s, robust sigma (1.4826 MAD) fitted as sqrt(abs^2 + (fraction |u|)^2) over bins of |u|, scaled to the white "
      "per-step sigma at dt = " + g(estimation.dt) + " s by sqrt(W/dt)";
  const std::string rb = "; range/bearing: residuals against ground truth (landmarks and robots), standard deviation "
                         "of the inliers (within " + g(estimation.outlier_k) + " robust sigma of the median)";
  // The fit's runs: the window, clipped to where every robot has odometry and truth (the replay's default window).
  const TimeSplit all = default_split(dataset, replay);
  const TimeWindow run{std::max(window.start, all.train.start), std::min(window.end, all.test.end)};
  if (!(run.end > run.start)) throw std::invalid_argument("fit_noise_model: the window has no replay data");
  MrclamOptions o = options_for(replay, run);
  switch (kind) {
    case NoiseModelKind::kWhite:
      m.method = white + rb + ".";
      break;
    case NoiseModelKind::kWindow: {
      double best = std::numeric_limits<double>::infinity();
      for (double W : estimation.windows) {
        MrclamNoise n = floored(estimate_on(dataset, window, estimation, W).recommended);
        n.range_sigma = m.noise.range_sigma;
        n.bearing_sigma = m.noise.bearing_sigma;
        o.noise = n;
        const Consistency c = centralized_consistency(mrclam_run_input(dataset, o));
        m.nis_by_window.emplace_back(W, c.mean_nis);
        m.nis_target = c.nis_target;
        const double miss = std::abs(std::log(c.mean_nis / c.nis_target));
        if (miss < best) {
          best = miss;
          m.window_s = W;
          m.noise.odometry = n.odometry;
        }
      }
      m.method = "odometry: as below at the averaging window W = " + g(m.window_s) + " s, chosen among {";
      for (std::size_t i = 0; i < estimation.windows.size(); ++i) {
        m.method += (i ? ", " : "") + g(estimation.windows[i]);
      }
      m.method += "} s as the one whose centralized-EKF mean NIS of accepted readings over the window is nearest " +
                  g(m.nis_target) + " (the chi2_2 mean truncated at the gate); " + white + rb + ".";
      break;
    }
    case NoiseModelKind::kNis:
    case NoiseModelKind::kNees: {
      o.noise = m.noise;
      ScaleFitOptions f = fit;
      f.target = kind == NoiseModelKind::kNis ? FitTarget::kNis : FitTarget::kNees;
      f.measurements = false;
      m.fit = fit_noise_scale(mrclam_run_input(dataset, o), f);
      m.scale = m.fit.scale;
      m.noise.odometry = scaled(m.noise.odometry, m.scale);
      m.method = white + ", then every odometry sigma times c = " + g(m.scale) + ", fitted so that the centralized " +
                 "EKF's " + (kind == NoiseModelKind::kNis
                                 ? "mean NIS of the readings its gate accepted"
                                 : "mean pose NEES (3 dof, against ground truth)") +
                 " over the window equals " + g(m.fit.target) +
                 (kind == NoiseModelKind::kNis ? " (the chi2_2 mean truncated at the gate)" : "") +
                 (m.fit.bracketed ? "" : " [not reached inside the search bracket]") + rb + ".";
      break;
    }
    case NoiseModelKind::kInflate:
    case NoiseModelKind::kInflateKeptGate: {
      o.noise = m.noise;
      ScaleFitOptions f = fit;
      f.target = FitTarget::kNees;
      f.measurements = true;
      f.keep_gate = kind == NoiseModelKind::kInflateKeptGate;
      m.fit = fit_noise_scale(mrclam_run_input(dataset, o), f);
      m.scale = m.fit.scale;
      m.noise.odometry = scaled(m.noise.odometry, m.scale);
      m.noise.range_sigma *= m.scale;
      m.noise.bearing_sigma *= m.scale;
      m.method = white + rb + "; then every sigma (odometry, range, bearing) times c = " + g(m.scale) +
                 ", fitted so that the centralized EKF's mean pose NEES (3 dof, against ground truth) over the " +
                 "window " +
                 "equals " + g(m.fit.target) + (m.fit.bracketed ? "" : " [not reached inside the search bracket]") +
                 ": a covariance inflation for the time-correlated errors of odometry and readings" +
                 (f.keep_gate ? "; the gate probability lowered so that its chi2_2 threshold is divided by c^2 "
                                "(it rejects what it rejected with the white model)."
                              : "; the gate probability unchanged.");
      if (f.keep_gate) m.gate_probability = gate_probability_kept(replay.gate.probability, 2, m.scale);
      break;
    }
  }
  return m;
}

}  // namespace coopnav::datasets
