#include "coopnav/sim/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "coopnav/models/angles.hpp"
#include "coopnav/models/measurement_models.hpp"
#include "coopnav/models/pose2.hpp"

namespace coopnav::sim {

using io::MotionSpec;
using models::MeasurementKind;
using models::Rng;
namespace streams = models::streams;
using L = models::Pose2Layout;

namespace {

/// Stream id of random-graph entry e of an observer (world domain, run independent).
std::uint64_t graph_stream(std::size_t entry) { return (static_cast<std::uint64_t>(entry) << 8) | streams::kMeasurementGraph; }

/// True (V, omega) of a segments motion at time t.
Eigen::VectorXd segments_input(const MotionSpec& m, double t) {
  double total = 0.0;
  for (const auto& s : m.segments) total += s.duration;
  double tau = t;
  if (m.repeat) tau = std::fmod(t, total);
  double start = 0.0;
  for (const auto& s : m.segments) {
    // half-open [start, start + duration); a tiny slack so that t_k = k dt at a boundary lands in the next segment
    if (tau < start + s.duration - 1e-9) return models::make_unicycle_input(s.speed, s.turn_rate);
    start += s.duration;
  }
  const auto& last = m.segments.back();  // past the end without repeat: hold the last segment
  return models::make_unicycle_input(last.speed, last.turn_rate);
}

/// Random walk inside a box: a new turn rate ~ U[-max, max] every change_every seconds; when the robot is outside
/// the box shrunk by one turning diameter (2 V / omega_max), it turns toward the box centre at up to omega_max.
/// Turning back takes at most half a circle, i.e. one diameter, so the robot stays in the box (if the box is
/// larger than two diameters; else the margin is capped at a quarter of the box and it may leave slightly).
class RandomWalk {
public:
  RandomWalk(const MotionSpec& m, double dt, std::uint64_t seed, int robot)
      : m_(m), dt_(dt), rng_(seed, static_cast<std::uint64_t>(robot), streams::kMotion) {
    change_steps_ = std::max(1L, std::lround(m.change_every / dt));
    const Eigen::Vector2d size = m.box_max - m.box_min;
    const double diameter = 2.0 * m.speed / m.max_turn_rate;
    margin_ = std::min(diameter, 0.25 * size.minCoeff());
    centre_ = 0.5 * (m.box_min + m.box_max);
  }
  Eigen::VectorXd input(long k, const Eigen::VectorXd& x) {
    if (k % change_steps_ == 0) omega_cmd_ = rng_.uniform(-m_.max_turn_rate, m_.max_turn_rate);  // always drawn
    double omega = omega_cmd_;
    const Eigen::Vector2d p = models::position_of(x);
    const bool outside_inner = (p.array() < (m_.box_min.array() + margin_)).any() ||
                               (p.array() > (m_.box_max.array() - margin_)).any();
    if (outside_inner) {
      const Eigen::Vector2d to_c = centre_ - p;
      const double err = models::angle_diff(std::atan2(to_c.y(), to_c.x()), models::heading_of(x));
      if (std::abs(err) > 0.25 * models::kPi) {  // not heading roughly inward: turn back
        omega = std::copysign(std::min(m_.max_turn_rate, std::abs(err) / dt_), err);
      }
    }
    return models::make_unicycle_input(m_.speed, omega);
  }

private:
  const MotionSpec& m_;
  double dt_;
  Rng rng_;
  long change_steps_ = 1;
  double margin_ = 0.0;
  Eigen::Vector2d centre_;
  double omega_cmd_ = 0.0;
};

Eigen::MatrixXd diag_cov(const Eigen::VectorXd& sigmas) { return sigmas.array().square().matrix().asDiagonal(); }

}  // namespace

Simulator::Simulator(io::Scenario scenario) : scenario_(std::move(scenario)) {
  const long K = scenario_.num_steps;
  const double dt = scenario_.dt;
  robot_ids_ = scenario_.robot_ids();
  const std::size_t n = scenario_.robots.size();
  truth_.resize(n);
  inputs_.resize(n);
  plan_.assign(n, std::vector<std::vector<PlannedMeasurement>>(static_cast<std::size_t>(K + 1)));

  // World: true inputs and poses, x(k+1) = f(x(k), u(k)) with the filters' own Unicycle (eq. (1), noise-free).
  for (std::size_t i = 0; i < n; ++i) {
    const io::RobotConfig& rc = scenario_.robots[i];
    models_.emplace_back(rc.odometry_noise);
    std::optional<RandomWalk> walk;
    if (rc.motion.type == MotionSpec::Type::RandomWalk) walk.emplace(rc.motion, dt, scenario_.seed, rc.id);
    Eigen::VectorXd x = models::make_pose(rc.initial_pose.x(), rc.initial_pose.y(), rc.initial_pose.z());
    truth_[i].reserve(static_cast<std::size_t>(K + 1));
    inputs_[i].reserve(static_cast<std::size_t>(K));
    truth_[i].push_back(x);
    for (long k = 0; k < K; ++k) {
      Eigen::VectorXd u;
      switch (rc.motion.type) {
        case MotionSpec::Type::Constant: u = models::make_unicycle_input(rc.motion.speed, rc.motion.turn_rate); break;
        case MotionSpec::Type::Segments: u = segments_input(rc.motion, scenario_.time_of(k)); break;
        case MotionSpec::Type::RandomWalk: u = walk->input(k, x); break;
      }
      x = models_[i].propagate(x, u, dt);
      inputs_[i].push_back(u);
      truth_[i].push_back(x);
    }
  }

  // World: the measurement plan. Explicit schedule entries first, then random graphs; duplicates of
  // (observer, kind, target) within a step keep the first.
  for (long k = 1; k <= K; ++k) {
    for (const io::ScheduleEntry& e : scenario_.schedule) {
      if (!e.active_at(k) || !in_team(e.observer, k)) continue;
      auto& list = plan_[static_cast<std::size_t>(index(e.observer))][static_cast<std::size_t>(k)];
      if (e.kind == MeasurementKind::AbsolutePosition) {
        list.push_back({e.kind, -1});
        continue;
      }
      for (int target : e.targets_at(k)) {
        if (models::is_relative(e.kind) && !in_team(target, k)) continue;
        list.push_back({e.kind, target});
      }
    }
  }
  for (std::size_t g = 0; g < scenario_.random_graphs.size(); ++g) {
    const io::RandomGraphEntry& e = scenario_.random_graphs[g];
    for (int a : e.observers) {
      Rng rng(scenario_.seed, static_cast<std::uint64_t>(a), graph_stream(g));
      auto& per_step = plan_[static_cast<std::size_t>(index(a))];
      for (long k = 1; k <= K; ++k) {
        if (!e.active_at(k)) continue;
        for (int b : e.targets) {
          if (b == a) continue;
          // Both draws are always consumed, so membership changes never shift later decisions.
          const bool hit = rng.bernoulli(e.probability);
          const std::size_t kind_index = static_cast<std::size_t>(rng.index(e.kinds.size()));
          if (hit && in_team(a, k) && in_team(b, k)) per_step[static_cast<std::size_t>(k)].push_back({e.kinds[kind_index], b});
        }
      }
    }
  }
  for (auto& per_robot : plan_) {
    for (auto& list : per_robot) {
      auto key = [](const PlannedMeasurement& p) { return std::make_pair(static_cast<int>(p.kind), p.target); };
      std::stable_sort(list.begin(), list.end(), [&](const auto& a, const auto& b) { return key(a) < key(b); });
      list.erase(std::unique(list.begin(), list.end(), [&](const auto& a, const auto& b) { return key(a) == key(b); }),
                 list.end());
    }
  }
}

int Simulator::index(int robot) const {
  const int i = scenario_.robot_index(robot);
  if (i < 0) throw std::out_of_range("simulator: no robot " + std::to_string(robot));
  return i;
}

const Eigen::VectorXd& Simulator::truth(int robot, long k) const {
  return truth_.at(static_cast<std::size_t>(index(robot))).at(static_cast<std::size_t>(k));
}
const std::vector<Eigen::VectorXd>& Simulator::truth_trajectory(int robot) const {
  return truth_[static_cast<std::size_t>(index(robot))];
}
const Eigen::VectorXd& Simulator::true_input(int robot, long k) const {
  return inputs_.at(static_cast<std::size_t>(index(robot))).at(static_cast<std::size_t>(k));
}
bool Simulator::in_team(int robot, long k) const { return scenario_.robot(robot).in_team(scenario_.time_of(k)); }
const std::vector<PlannedMeasurement>& Simulator::planned(int observer, long k) const {
  return plan_.at(static_cast<std::size_t>(index(observer))).at(static_cast<std::size_t>(k));
}
const models::Unicycle& Simulator::motion_model(int robot) const { return models_[static_cast<std::size_t>(index(robot))]; }

InitialCondition Simulator::initial_condition(int robot, std::uint64_t run) const {
  const io::RobotConfig& rc = scenario_.robot(robot);
  InitialCondition ic;
  ic.P = diag_cov(rc.initial_sigma);
  ic.x_hat = truth(robot, 0);
  if (scenario_.initial_estimate == "sampled") {
    Rng rng(scenario_.seed, static_cast<std::uint64_t>(robot), streams::noise_stream(streams::kInitialEstimate, run));
    ic.x_hat += rng.normal(rc.initial_sigma);
    ic.x_hat(L::kPhi) = models::wrap_angle(ic.x_hat(L::kPhi));
  }
  return ic;
}

Eigen::Vector2d Simulator::true_landmark_position(int landmark_id, std::uint64_t run) const {
  const io::Landmark& l = scenario_.landmark(landmark_id);
  Rng rng(scenario_.seed, static_cast<std::uint64_t>(landmark_id), streams::noise_stream(streams::kLandmark, run));
  return l.position + rng.normal(Eigen::Vector2d::Constant(l.sigma));
}

std::vector<models::StepData> Simulator::generate(const StreamOptions& options) const {
  std::vector<models::StepData> out;
  out.reserve(static_cast<std::size_t>(num_steps()));
  SensorStream s(*this, options);
  while (!s.done()) out.push_back(s.next());
  return out;
}

SensorStream::SensorStream(const Simulator& sim, StreamOptions options) : sim_(&sim), options_(options) {
  const io::Scenario& sc = sim.scenario();
  for (std::size_t i = 0; i < sc.robots.size(); ++i) {
    const int id = sc.robots[i].id;
    if (options_.robot && *options_.robot != id) continue;
    robots_.push_back(static_cast<int>(i));
    const auto rid = static_cast<std::uint64_t>(id);
    odometry_rng_.emplace_back(sc.seed, rid, streams::noise_stream(streams::kOdometryNoise, options_.run));
    measurement_rng_.emplace_back(sc.seed, rid, streams::noise_stream(streams::kMeasurementNoise, options_.run));
  }
  if (options_.robot && robots_.empty()) throw std::out_of_range("SensorStream: no robot " + std::to_string(*options_.robot));
  for (const auto& l : sc.landmarks) landmark_truth_.push_back(sim.true_landmark_position(l.id, options_.run));
}

models::StepData SensorStream::next() {
  if (done()) throw std::out_of_range("SensorStream::next: past the last step");
  const io::Scenario& sc = sim_->scenario();
  const long k = next_step_++;
  models::StepData data;
  data.step = k;
  data.t = sc.time_of(k);

  for (std::size_t r = 0; r < robots_.size(); ++r) {
    const io::RobotConfig& rc = sc.robots[static_cast<std::size_t>(robots_[r])];
    if (!sim_->in_team(rc.id, k)) continue;
    // Odometry u_m(k-1) = u(k-1) + eta; sigma_V = speed_fraction |V| (+ speed_abs) of the true V, as in the paper.
    const Eigen::VectorXd& u = sim_->true_input(rc.id, k - 1);
    models::Rng& rng = odometry_rng_[r];
    Eigen::VectorXd sig(models::UnicycleInputLayout::kDim);
    sig(models::UnicycleInputLayout::kV) = rc.odometry_noise.speed_sigma(u(models::UnicycleInputLayout::kV));
    sig(models::UnicycleInputLayout::kOmega) = rc.odometry_noise.turn_rate_sigma;
    models::OdometrySample o;
    o.robot = rc.id;
    o.step = k;
    o.t = data.t;
    o.u = u + rng.normal(sig);
    o.Q = sim_->motion_model(rc.id).input_noise(o.u);  // what the filter can compute: Q at the measured input
    data.odometry.push_back(std::move(o));
  }

  for (std::size_t r = 0; r < robots_.size(); ++r) {
    const io::RobotConfig& rc = sc.robots[static_cast<std::size_t>(robots_[r])];
    const Eigen::VectorXd& x_a = sim_->truth(rc.id, k);
    for (const PlannedMeasurement& p : sim_->planned(rc.id, k)) {
      models::MeasurementSample m;
      m.step = k;
      m.t = data.t;
      m.observer = rc.id;
      m.target = p.target;
      m.kind = p.kind;
      const Eigen::VectorXd& sig = rc.sensor_noise.at(p.kind);
      m.R = diag_cov(sig);
      Eigen::VectorXd h;
      if (p.kind == MeasurementKind::KnownLandmark) {
        const int li = static_cast<int>(std::find_if(sc.landmarks.begin(), sc.landmarks.end(),
                                                     [&](const io::Landmark& l) { return l.id == p.target; }) -
                                        sc.landmarks.begin());
        const io::Landmark& l = sc.landmarks[static_cast<std::size_t>(li)];
        h = models::KnownLandmarkModel(landmark_truth_[static_cast<std::size_t>(li)]).predict(x_a, nullptr);
        m.landmark_position = l.position;
        m.landmark_covariance = Eigen::Matrix2d::Identity() * (l.sigma * l.sigma);
      } else if (models::is_relative(p.kind)) {
        const Eigen::VectorXd& x_b = sim_->truth(p.target, k);
        h = models::make_measurement_model(p.kind)->predict(x_a, &x_b);
      } else {
        h = models::make_measurement_model(p.kind)->predict(x_a, nullptr);
      }
      // z = h(x_a, x_b) + nu, nu ~ N(0, R)  (3); angles wrapped.
      m.z = h + measurement_rng_[r].normal(sig);
      const auto& comps = models::measurement_components(p.kind);
      for (std::size_t c = 0; c < comps.size(); ++c) {
        if (comps[c].is_angle) m.z(static_cast<Eigen::Index>(c)) = models::wrap_angle(m.z(static_cast<Eigen::Index>(c)));
      }
      data.measurements.push_back(std::move(m));
    }
  }
  // robots_ is in ascending id and each observer's list is in (kind, target) order, so this is canonical already;
  // the sort documents (and guarantees) it.
  std::stable_sort(data.measurements.begin(), data.measurements.end(), models::canonical_less);
  return data;
}

}  // namespace coopnav::sim
