#include "coopnav/datasets/mrclam_noise.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "coopnav/models/angles.hpp"

namespace coopnav::datasets {

namespace {

constexpr double kMadToSigma = 1.482602218505602;

double median_of(std::vector<double>& v) {
  if (v.empty()) return 0.0;
  const std::size_t n = v.size();
  std::nth_element(v.begin(), v.begin() + static_cast<long>(n / 2), v.end());
  double m = v[n / 2];
  if (n % 2 == 0) m = 0.5 * (m + *std::max_element(v.begin(), v.begin() + static_cast<long>(n / 2)));
  return m;
}

/// Longest ground-truth gap over [a, b] (including the samples bracketing a and b).
double truth_gap(const std::vector<PoseRecord>& gt, double a, double b) {
  if (gt.empty() || a < gt.front().t || b > gt.back().t) return std::numeric_limits<double>::infinity();
  auto lo = std::upper_bound(gt.begin(), gt.end(), a, [](double v, const PoseRecord& p) { return v < p.t; });
  if (lo != gt.begin()) --lo;
  double gap = 0.0;
  for (auto it = lo; it + 1 != gt.end(); ++it) {
    gap = std::max(gap, (it + 1)->t - it->t);
    if ((it + 1)->t >= b) break;
  }
  return gap;
}

/// Time average of the zero-order-held odometry over [a, b] (Unix s); zero before the first sample.
Eigen::Vector2d held_average(const std::vector<OdometryRecord>& od, double a, double b) {
  auto j = static_cast<std::size_t>(
      std::upper_bound(od.begin(), od.end(), a, [](double v, const OdometryRecord& r) { return v < r.t; }) - od.begin());
  Eigen::Vector2d held = j == 0 ? Eigen::Vector2d::Zero() : Eigen::Vector2d(od[j - 1].v, od[j - 1].omega);
  Eigen::Vector2d integral = Eigen::Vector2d::Zero();
  double cur = a;
  while (j < od.size() && od[j].t < b) {
    integral += held * (od[j].t - cur);
    cur = od[j].t;
    held = {od[j].v, od[j].omega};
    ++j;
  }
  integral += held * (b - cur);
  return integral / (b - a);
}

struct Pair {
  double e;  ///< error
  double u;  ///< |measured input|
};

SigmaFit fit_sigma(const std::vector<Pair>& data, const std::vector<double>& edges, double moving) {
  SigmaFit f;
  std::vector<double> e, ratio;
  for (const auto& p : data) {
    e.push_back(p.e);
    if (p.u > moving) ratio.push_back(std::abs(p.e) / p.u);
  }
  f.constant = robust_stats(e, 1e9).sigma;
  f.fraction = kMadToSigma * median_of(ratio);  // |e|/|u| of a zero-mean normal: median = 0.6745 sigma/|u|
  // Weighted least squares of sigma_bin^2 = A + B u_bin^2 over the bins.
  double s00 = 0, s01 = 0, s11 = 0, r0 = 0, r1 = 0, w_total = 0, wsum_y = 0;
  for (std::size_t b = 0; b + 1 < edges.size(); ++b) {
    std::vector<double> eb, ub;
    for (const auto& p : data) {
      if (p.u >= edges[b] && p.u < edges[b + 1]) {
        eb.push_back(p.e);
        ub.push_back(p.u);
      }
    }
    if (eb.size() < 30) continue;
    const double s = robust_stats(eb, 1e9).sigma, u = median_of(ub);
    const double w = static_cast<double>(eb.size()), x = u * u, y = s * s;
    s00 += w;
    s01 += w * x;
    s11 += w * x * x;
    r0 += w * y;
    r1 += w * x * y;
    w_total += w;
    wsum_y += w * y;
  }
  if (w_total == 0.0) return f;
  double A = 0.0, B = 0.0;
  const double det = s00 * s11 - s01 * s01;
  if (det > 1e-300) {
    A = (s11 * r0 - s01 * r1) / det;
    B = (s00 * r1 - s01 * r0) / det;
  }
  if (det <= 1e-300 || B < 0.0) {
    B = 0.0;
    A = wsum_y / w_total;
  } else if (A < 0.0) {
    A = 0.0;
    B = s11 > 0.0 ? r1 / s11 : 0.0;
  }
  f.abs = std::sqrt(A);
  f.fit_fraction = std::sqrt(B);
  return f;
}

OdometryNoiseReport odometry_report(const std::vector<const RobotData*>& robots, double origin, double start,
                                    double end, const NoiseEstimationOptions& o) {
  OdometryNoiseReport rep;
  auto errors = [&](double W, std::vector<Pair>* ev, std::vector<Pair>* ew) {
    for (const RobotData* r : robots) {
      const double first = std::max({start, r->odometry.front().t - origin, r->groundtruth.front().t - origin});
      const double last = std::min(end, r->groundtruth.back().t - origin);
      for (double a = first; a + W <= last; a += W) {
        const double ta = origin + a, tb = origin + a + W;
        if (truth_gap(r->groundtruth, ta, tb) > o.max_truth_gap) continue;
        const Eigen::Vector3d pa = interpolate_pose(r->groundtruth, ta), pb = interpolate_pose(r->groundtruth, tb);
        const double dth = models::angle_diff(pb.z(), pa.z());
        const double thm = pa.z() + 0.5 * dth;
        const double v_gt = ((pb - pa).head<2>().dot(Eigen::Vector2d(std::cos(thm), std::sin(thm)))) / W;
        const double w_gt = dth / W;
        // The commands that drive the motion over [ta, tb] were stamped odometry_delay earlier.
        const Eigen::Vector2d u = held_average(r->odometry, ta - o.odometry_delay, tb - o.odometry_delay);
        ev->push_back({u.x() - v_gt, std::abs(u.x())});
        ew->push_back({u.y() - w_gt, std::abs(u.y())});
      }
    }
  };
  for (double W : o.windows) {
    std::vector<Pair> ev, ew;
    errors(W, &ev, &ew);
    std::vector<double> a, b;
    for (const auto& p : ev) a.push_back(p.e);
    for (const auto& p : ew) b.push_back(p.e);
    const double sv = robust_stats(a, 1e9).sigma, sw = robust_stats(b, 1e9).sigma;
    rep.sigma_at_window[W] = {sv, sw};
    const double scale = std::sqrt(W / o.dt);
    rep.sigma_at_dt[W] = {sv * scale, sw * scale};
  }
  std::vector<Pair> ev, ew;
  errors(o.window, &ev, &ew);
  rep.windows = static_cast<long>(ev.size());
  std::vector<double> a, b;
  for (const auto& p : ev) a.push_back(p.e);
  for (const auto& p : ew) b.push_back(p.e);
  rep.v = robust_stats(a, o.outlier_k);
  rep.omega = robust_stats(b, o.outlier_k);
  rep.v_fit = fit_sigma(ev, {0.0, 0.02, 0.05, 0.1, 0.15, 0.2, 0.3, 1e9}, o.moving_v);
  rep.omega_fit = fit_sigma(ew, {0.0, 0.05, 0.1, 0.2, 0.4, 0.7, 1e9}, o.moving_omega);
  return rep;
}

}  // namespace

RobustStats robust_stats(std::vector<double> e, double outlier_k) {
  RobustStats s;
  s.n = static_cast<long>(e.size());
  if (e.empty()) return s;
  std::vector<double> tmp = e;
  s.median = median_of(tmp);
  std::vector<double> dev;
  dev.reserve(e.size());
  for (double x : e) dev.push_back(std::abs(x - s.median));
  s.sigma = kMadToSigma * median_of(dev);
  double sum = 0.0, sum2 = 0.0;
  long n_in = 0;
  for (double x : e) {
    if (std::abs(x - s.median) > outlier_k * s.sigma) continue;
    sum += x;
    sum2 += x * x;
    ++n_in;
  }
  s.outlier_fraction = 1.0 - static_cast<double>(n_in) / static_cast<double>(e.size());
  if (n_in > 0) {
    s.inlier_mean = sum / static_cast<double>(n_in);
    s.inlier_std = std::sqrt(std::max(0.0, sum2 / static_cast<double>(n_in) - s.inlier_mean * s.inlier_mean));
  }
  return s;
}

NoiseReport estimate_mrclam_noise(const Dataset& d, const NoiseEstimationOptions& o) {
  NoiseReport rep;
  const double origin = d.time_origin();
  rep.start = o.start.value_or(0.0);
  rep.end = o.duration ? rep.start + *o.duration : d.time_end() - origin;
  std::vector<const RobotData*> all;
  for (const auto& [id, r] : d.robots) {
    all.push_back(&r);
    rep.odometry_by_robot[id] = odometry_report({&r}, origin, rep.start, rep.end, o);
  }
  rep.odometry = odometry_report(all, origin, rep.start, rep.end, o);

  // Range and bearing residuals.
  std::vector<double> er_l, eb_l, er_r, eb_r;
  for (const auto& [id, r] : d.robots) {
    for (const auto& m : r.measurements) {
      const double t = m.t - origin;
      if (t < rep.start || t > rep.end) continue;
      if (truth_gap(r.groundtruth, m.t, m.t) > o.max_truth_gap) continue;
      Eigen::Vector2d target;
      const bool landmark = d.is_landmark(m.subject);
      if (landmark) {
        target = d.landmarks.at(m.subject).position;
      } else if (d.is_robot(m.subject) && m.subject != id) {
        const auto& gt = d.robots.at(m.subject).groundtruth;
        if (truth_gap(gt, m.t, m.t) > o.max_truth_gap) continue;
        target = interpolate_pose(gt, m.t).head<2>();
      } else {
        continue;
      }
      const Eigen::Vector3d xo = interpolate_pose(r.groundtruth, m.t);
      const Eigen::Vector2d dp = target - xo.head<2>();
      const double er = m.range - dp.norm();
      const double eb = models::angle_diff(m.bearing, std::atan2(dp.y(), dp.x()) - xo.z());
      (landmark ? er_l : er_r).push_back(er);
      (landmark ? eb_l : eb_r).push_back(eb);
    }
  }
  auto report = [&](const std::vector<double>& er, const std::vector<double>& eb) {
    MeasurementNoiseReport m;
    m.n = static_cast<long>(er.size());
    m.range = robust_stats(er, o.outlier_k);
    m.bearing = robust_stats(eb, o.outlier_k);
    long out = 0;
    for (std::size_t i = 0; i < er.size(); ++i) {
      if (std::abs(er[i] - m.range.median) > o.outlier_k * m.range.sigma ||
          std::abs(eb[i] - m.bearing.median) > o.outlier_k * m.bearing.sigma) {
        ++out;
      }
    }
    m.outlier_fraction = m.n ? static_cast<double>(out) / static_cast<double>(m.n) : 0.0;
    return m;
  };
  rep.landmarks = report(er_l, eb_l);
  rep.robots = report(er_r, eb_r);
  std::vector<double> er = er_l, eb = eb_l;
  er.insert(er.end(), er_r.begin(), er_r.end());
  eb.insert(eb.end(), eb_r.begin(), eb_r.end());
  rep.all = report(er, eb);

  const double scale = std::sqrt(o.window / o.dt);
  rep.recommended.odometry.v_abs = rep.odometry.v_fit.abs * scale;
  rep.recommended.odometry.v_fraction = rep.odometry.v_fit.fit_fraction * scale;
  rep.recommended.odometry.omega_abs = rep.odometry.omega_fit.abs * scale;
  rep.recommended.odometry.omega_fraction = rep.odometry.omega_fit.fit_fraction * scale;
  rep.recommended.range_sigma = rep.all.range.inlier_std;
  rep.recommended.bearing_sigma = rep.all.bearing.inlier_std;
  return rep;
}

}  // namespace coopnav::datasets
