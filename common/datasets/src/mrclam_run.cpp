#include "coopnav/datasets/mrclam_run.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>
#include <tuple>

#include "coopnav/models/angles.hpp"
#include "coopnav/models/unicycle.hpp"

namespace coopnav::datasets {

using models::MeasurementKind;

double OdometryNoise::v_sigma(double v) const { return std::hypot(v_abs, v_fraction * std::abs(v)); }
double OdometryNoise::omega_sigma(double omega) const {
  return std::hypot(omega_abs, omega_fraction * std::abs(omega));
}

Eigen::Vector3d interpolate_pose(const std::vector<PoseRecord>& gt, double t) {
  if (gt.empty()) throw std::invalid_argument("interpolate_pose: no ground truth");
  auto pose = [](const PoseRecord& p) { return Eigen::Vector3d(p.x, p.y, models::wrap_angle(p.theta)); };
  if (t <= gt.front().t) return pose(gt.front());
  if (t >= gt.back().t) return pose(gt.back());
  // First sample with time > t; its predecessor has time <= t.
  auto hi = std::upper_bound(gt.begin(), gt.end(), t, [](double v, const PoseRecord& p) { return v < p.t; });
  auto lo = hi - 1;
  const double span = hi->t - lo->t;
  const double a = span > 0.0 ? (t - lo->t) / span : 0.0;
  Eigen::Vector3d out;
  out.x() = lo->x + a * (hi->x - lo->x);
  out.y() = lo->y + a * (hi->y - lo->y);
  out.z() = models::wrap_angle(lo->theta + a * models::angle_diff(hi->theta, lo->theta));
  return out;
}

Eigen::Vector3d held_odometry_motion(const std::vector<OdometryRecord>& od, double origin, double t0, double t1) {
  // Compose constant-(v, omega) arcs: a unicycle at heading th moves by v/omega [sin(th + w dt) - sin th,
  // cos th - cos(th + w dt)] (the limit v dt [cos th, sin th] for omega -> 0).
  double x = 0.0, y = 0.0, th = 0.0;
  auto hi = std::upper_bound(od.begin(), od.end(), t0, [&](double t, const OdometryRecord& r) { return t < r.t - origin; });
  double v = hi == od.begin() ? 0.0 : (hi - 1)->v, w = hi == od.begin() ? 0.0 : (hi - 1)->omega;
  double cur = t0;
  while (cur < t1) {
    const double next = hi == od.end() ? t1 : std::min(t1, hi->t - origin);
    const double dt = next - cur;
    if (std::abs(w * dt) < 1e-9) {
      x += v * dt * std::cos(th + 0.5 * w * dt);
      y += v * dt * std::sin(th + 0.5 * w * dt);
    } else {
      x += v / w * (std::sin(th + w * dt) - std::sin(th));
      y += v / w * (std::cos(th) - std::cos(th + w * dt));
    }
    th += w * dt;
    cur = next;
    if (hi != od.end() && hi->t - origin <= cur) {
      v = hi->v, w = hi->omega;
      ++hi;
    }
  }
  return {x, y, th};
}

Eigen::Vector2d move_reading(const Eigen::Vector2d& z, const Eigen::Vector3d& motion) {
  const Eigen::Vector2d q = z(0) * Eigen::Vector2d(std::cos(z(1)), std::sin(z(1))) - motion.head<2>();
  const double c = std::cos(motion(2)), s = std::sin(motion(2));
  const Eigen::Vector2d q1(c * q.x() + s * q.y(), -s * q.x() + c * q.y());  // R(dtheta)^T q
  return {q1.norm(), std::atan2(q1.y(), q1.x())};
}

namespace {

std::vector<int> run_robots(const Dataset& d, const MrclamOptions& o) {
  if (o.robots.empty()) return d.robot_ids();
  std::vector<int> ids = o.robots;
  std::sort(ids.begin(), ids.end());
  if (std::adjacent_find(ids.begin(), ids.end()) != ids.end()) {
    throw std::invalid_argument("mrclam options: a robot is listed twice in 'robots'");
  }
  for (int id : ids) {
    if (!d.is_robot(id)) throw std::invalid_argument("mrclam options: robot " + std::to_string(id) + " is not in the dataset");
  }
  return ids;
}

}  // namespace

MrclamWindow mrclam_window(const Dataset& d, const MrclamOptions& o) {
  if (!(o.dt > 0.0) || !std::isfinite(o.dt)) throw std::invalid_argument("mrclam options: dt must be > 0");
  const auto ids = run_robots(d, o);
  if (ids.empty()) throw std::invalid_argument("mrclam options: no robots");
  const double origin = d.time_origin();
  double first = -std::numeric_limits<double>::infinity(), last = std::numeric_limits<double>::infinity();
  for (int id : ids) {
    const auto& r = d.robots.at(id);
    first = std::max({first, r.odometry.front().t - origin, r.groundtruth.front().t - origin});
    last = std::min({last, r.odometry.back().t - origin, r.groundtruth.back().t - origin});
  }
  MrclamWindow w;
  w.dt = o.dt;
  w.start = o.start.value_or(first);
  const double duration = o.duration.value_or(last - w.start);
  if (!std::isfinite(w.start) || !std::isfinite(duration) || duration < o.dt) {
    throw std::invalid_argument("mrclam options: the window [" + std::to_string(w.start) + ", " +
                                std::to_string(w.start + duration) + "] s holds no step of dt = " +
                                std::to_string(o.dt) + " s");
  }
  const double data_end = d.time_end() - origin;
  if (w.start < 0.0 || w.start + duration > data_end + o.dt) {
    throw std::invalid_argument("mrclam options: the window [" + std::to_string(w.start) + ", " +
                                std::to_string(w.start + duration) + "] s is outside the data [0, " +
                                std::to_string(data_end) + "] s");
  }
  w.steps = static_cast<long>(std::floor(duration / o.dt + 1e-9));
  return w;
}

long mrclam_step_of(const MrclamWindow& w, double t) {
  return static_cast<long>(std::ceil((t - w.start) / w.dt - 1e-9));
}

data::RunInput mrclam_run_input(const Dataset& d, const MrclamOptions& o, MrclamReplayStats* stats_out) {
  const auto ids = run_robots(d, o);
  const MrclamWindow w = mrclam_window(d, o);
  const double origin = d.time_origin();
  const long K = w.steps;
  MrclamReplayStats st;
  st.start = w.start;
  st.end = w.time_of(K);
  st.time_origin = origin;
  st.steps = K;
  const std::set<int> in_run(ids.begin(), ids.end());

  data::RunInput in;
  in.dt = o.dt;
  in.steps.resize(static_cast<std::size_t>(K));
  for (long k = 1; k <= K; ++k) {
    auto& s = in.steps[static_cast<std::size_t>(k - 1)];
    s.step = k;
    s.t = static_cast<double>(k) * o.dt;
  }

  const auto motion = std::make_shared<models::Unicycle>(
      models::UnicycleNoise{o.noise.odometry.v_fraction, o.noise.odometry.v_abs, o.noise.odometry.omega_abs});
  for (int id : ids) {
    const auto& r = d.robots.at(id);
    st.ignored_barcodes += r.ignored_measurements;

    // Truth at steps 0..K, and the initial estimate.
    auto& truth = in.truth[id];
    truth.reserve(static_cast<std::size_t>(K + 1));
    for (long k = 0; k <= K; ++k) truth.push_back(interpolate_pose(r.groundtruth, origin + w.time_of(k)));
    double gap = 0.0;
    for (std::size_t j = 1; j < r.groundtruth.size(); ++j) {
      const double a = r.groundtruth[j - 1].t - origin, b = r.groundtruth[j].t - origin;
      if (b >= w.start && a <= st.end) gap = std::max(gap, b - a);
    }
    st.max_truth_gap[id] = gap;
    estimation::RobotInit init;
    init.id = id;
    init.motion = motion;
    init.x0 = truth.front();
    init.P0 = o.initial_sigma.cwiseAbs2().asDiagonal();
    in.robots.push_back(init);

    // Odometry: time average of the zero-order-held (v, omega) over [t_k, t_{k+1}], each command acting
    // odometry_delay s after its stamp (the robots follow their commands with a lag).
    const auto& od = r.odometry;
    const double od_origin = origin - o.odometry_delay;  // od[j].t - od_origin: when command j acts
    std::size_t j = 0;  // number of samples with time <= current time
    double cur = w.time_of(0);
    while (j < od.size() && od[j].t - od_origin <= cur) ++j;
    Eigen::Vector2d held = j == 0 ? Eigen::Vector2d::Zero() : Eigen::Vector2d(od[j - 1].v, od[j - 1].omega);
    for (long k = 0; k < K; ++k) {
      const double a = w.time_of(k), b = w.time_of(k + 1);
      Eigen::Vector2d integral = Eigen::Vector2d::Zero();
      cur = a;
      while (j < od.size() && od[j].t - od_origin < b) {
        const double tj = od[j].t - od_origin;
        integral += held * (tj - cur);
        cur = tj;
        held = {od[j].v, od[j].omega};
        ++j;
      }
      integral += held * (b - cur);
      models::OdometrySample u;
      u.robot = id;
      u.step = k + 1;
      u.t = static_cast<double>(k + 1) * o.dt;
      u.u = integral / (b - a);
      const double sv = o.noise.odometry.v_sigma(u.u(0)), sw = o.noise.odometry.omega_sigma(u.u(1));
      u.Q = Eigen::Vector2d(sv * sv, sw * sw).asDiagonal();
      in.steps[static_cast<std::size_t>(k)].odometry.push_back(std::move(u));
    }

    // Measurements.
    const Eigen::Matrix2d R = Eigen::Vector2d(o.noise.range_sigma * o.noise.range_sigma,
                                              o.noise.bearing_sigma * o.noise.bearing_sigma).asDiagonal();
    for (const auto& m : r.measurements) {
      const long k = mrclam_step_of(w, m.t - origin);
      if (k < 1 || k > K) {
        ++st.outside_window;
        continue;
      }
      models::MeasurementSample z;
      z.step = k;
      z.t = static_cast<double>(k) * o.dt;
      z.observer = id;
      z.target = m.subject;
      z.z = Eigen::Vector2d(m.range, models::wrap_angle(m.bearing));
      if (o.compensate_observer_motion) {
        const Eigen::Vector3d motion =
            held_odometry_motion(r.odometry, origin - o.odometry_delay, m.t - origin, w.time_of(k));
        z.z = move_reading(z.z, motion);
        st.max_compensated_turn = std::max(st.max_compensated_turn, std::abs(motion(2)));
      }
      z.R = R;
      if (d.is_landmark(m.subject)) {
        if (!o.with_landmarks) {
          ++st.landmarks_disabled;
          continue;
        }
        const auto& l = d.landmarks.at(m.subject);
        z.kind = MeasurementKind::KnownLandmark;
        z.landmark_position = l.position;
        z.landmark_covariance = l.sigma.cwiseAbs2().asDiagonal();
      } else if (in_run.count(m.subject) && m.subject != id) {
        if (!o.robot_to_robot) {
          ++st.robots_disabled;
          continue;
        }
        z.kind = MeasurementKind::RangeBearing;
      } else {
        ++st.unknown_target;
        continue;
      }
      in.steps[static_cast<std::size_t>(k - 1)].measurements.push_back(std::move(z));
    }
  }

  // Canonical order within each step; the earliest of equal (observer, kind, target) is kept. Within one robot
  // the readings were appended in file (= time) order, and stable_sort keeps that order among equal keys.
  for (auto& s : in.steps) {
    auto& ms = s.measurements;
    std::stable_sort(ms.begin(), ms.end(), models::canonical_less);
    auto same = [](const models::MeasurementSample& a, const models::MeasurementSample& b) {
      return a.observer == b.observer && a.kind == b.kind && a.target == b.target;
    };
    const auto end = std::unique(ms.begin(), ms.end(), same);
    st.duplicates += static_cast<long>(ms.end() - end);
    ms.erase(end, ms.end());
    for (const auto& z : ms) {
      if (z.kind == MeasurementKind::KnownLandmark) ++st.landmark_measurements;
      else ++st.robot_measurements;
    }
  }

  for (int id : ids) {
    in.team.members.push_back({id, 3});
    in.description.state_dims[static_cast<std::uint32_t>(id)] = 3;
    in.description.input_dims[static_cast<std::uint32_t>(id)] = 2;
  }
  if (o.with_landmarks) {
    for (const auto& [s, _] : d.landmarks) in.description.landmarks[static_cast<std::uint32_t>(s)] = true;
  }
  in.team.gate = o.gate;
  in.team.ci = o.ci;
  in.team.ci.gate = o.gate;
  if (stats_out) *stats_out = st;
  return in;
}

}  // namespace coopnav::datasets

namespace coopnav::datasets {

double OdometryDelayEstimate::rms_at(double d) const {
  if (rms.empty()) throw std::logic_error("OdometryDelayEstimate::rms_at: no grid");
  return std::min_element(rms.begin(), rms.end(), [d](const auto& a, const auto& b) {
           return std::abs(a.first - d) < std::abs(b.first - d);
         })->second;
}

OdometryDelayEstimate estimate_odometry_delay(const Dataset& d, double start, double end, double W, double max_delay,
                                              double step) {
  if (!(end > start + W) || !(W > 0.0) || !(step > 0.0) || !(max_delay >= 0.0) || !std::isfinite(start) ||
      !std::isfinite(end)) {
    throw std::invalid_argument("estimate_odometry_delay: need finite start < end - window, window > 0, step > 0");
  }
  const double origin = d.time_origin();
  // Truth heading change over each window (the windows are the same for every candidate delay).
  struct Window {
    const RobotData* robot;
    double t, truth_rate;
  };
  std::vector<Window> windows;
  for (const auto& [id, r] : d.robots) {
    const auto& gt = r.groundtruth;
    const auto gap_free = [&](double a, double b) {
      auto lo = std::upper_bound(gt.begin(), gt.end(), origin + a, [](double t, const PoseRecord& p) { return t < p.t; });
      if (lo == gt.begin() || lo == gt.end()) return false;
      for (auto it = lo - 1; it + 1 != gt.end() && it->t < origin + b; ++it)
        if ((it + 1)->t - it->t > 0.1) return false;
      return true;
    };
    for (double t = start; t + W <= end; t += W) {
      if (!gap_free(t, t + W)) continue;
      const double h0 = interpolate_pose(gt, origin + t).z(), h1 = interpolate_pose(gt, origin + t + W).z();
      windows.push_back({&r, t, models::angle_diff(h1, h0) / W});
    }
  }
  OdometryDelayEstimate est;
  est.windows = static_cast<long>(windows.size());
  if (windows.empty()) throw std::invalid_argument("estimate_odometry_delay: no window with ground truth");
  double best = std::numeric_limits<double>::infinity();
  for (double delay = 0.0; delay <= max_delay + 1e-12; delay += step) {
    double se = 0.0;
    for (const auto& w : windows) {
      const double commanded = held_odometry_motion(w.robot->odometry, origin - delay, w.t, w.t + W).z() / W;
      se += (commanded - w.truth_rate) * (commanded - w.truth_rate);
    }
    const double rms = std::sqrt(se / static_cast<double>(windows.size()));
    est.rms.emplace_back(delay, rms);
    if (rms < best) best = rms, est.delay = delay;
  }
  return est;
}

}  // namespace coopnav::datasets
