#include "coopnav/graph/formation.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include "coopnav/graph/cooperative_graph.hpp"
#include "coopnav/graph/fixed_lag_smoother.hpp"
#include "coopnav/graph/graph_protocol.hpp"
#include "coopnav/graph/ins_track.hpp"
#include "coopnav/graph/three_view_update.hpp"
#include "coopnav/models/random.hpp"

namespace coopnav::graph {

namespace {

using Eigen::Matrix3d;
using Eigen::MatrixXd;
using Eigen::Vector3d;
using Eigen::VectorXd;
using I = ErrorIndex;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr double kDegPerHour = kDeg / 3600.0;
constexpr double kMilliG = 9.81e-3;

// Random streams of a run (models/random.hpp: one engine per (seed, robot, stream)).
constexpr std::uint64_t kStreamInitialError = 1;  // initial navigation error of a robot
constexpr std::uint64_t kStreamImuError = 2;      // constant drift and bias of a robot
constexpr std::uint64_t kStreamScene = 3;         // the ground points
constexpr std::uint64_t kStreamImages = 4;        // feature choice and pixel noise of update k: (k << 8) | 4

/// The information set of `robot` at its image `step` in the graph: inserted into its thread (section 6.1) with the
/// transitions from the previous node and, when the thread goes on, to the next one. Graph times are IMU steps.
NodeId information_set(CooperativeGraph& graph, int robot, const InsTrack& r, long step) {
  return insert_information_set(graph, information_set_message(graph, robot, r, step));
}

/// K = P H^T (H P H^T + D R D^T)^-1 of the augmented state (the smoother's gain, fixed_lag_smoother.hpp).
MatrixXd smoother_gain(const MatrixXd& P, const std::vector<FixedLagSmoother::Term>& terms, const MatrixXd& DRDt) {
  MatrixXd PHt = MatrixXd::Zero(P.rows(), DRDt.rows());
  for (const auto& t : terms) PHt += P.middleCols(15 * t.block, 15) * t.H.transpose();
  MatrixXd S = DRDt;
  for (const auto& t : terms) S += t.H * PHt.middleRows(15 * t.block, 15);
  return S.ldlt().solve(PHt.transpose()).transpose();
}

}  // namespace

ThreeViewUpdateOptions three_view_options(const FormationConfig& c) {
  ThreeViewUpdateOptions o;
  o.camera = c.camera;
  o.pixel_sigma = c.pixel_sigma;
  o.iterations = c.iterations;
  o.bias_compensation = c.bias_compensation;
  o.linear_measurement = c.linear_measurement;
  return o;
}

Matrix15d RobotErrorSigmas::covariance() const {
  Vector15d s;
  s.segment<3>(I::kP).setConstant(position);
  s.segment<3>(I::kV).setConstant(velocity);
  s.segment<3>(I::kPsi).setConstant(attitude_deg * kDeg);
  s.segment<3>(I::kD).setConstant(drift_deg_hr * kDegPerHour);
  s.segment<3>(I::kB).setConstant(bias_mg * kMilliG);
  return s.cwiseAbs2().asDiagonal();
}

PinholeCamera formation_downward_camera() {
  PinholeCamera cam;  // f = 500 px, 640 x 480, principal point at the centre
  // Camera axes in body axes: image x = body y (right wing), image y = -body x (backwards), optical axis = body z.
  cam.C_body_cam << 0.0, -1.0, 0.0,  //
      1.0, 0.0, 0.0,                 //
      0.0, 0.0, 1.0;
  return cam;
}

std::array<RobotErrorSigmas, 2> formation_table2() {
  return {RobotErrorSigmas{10.0, 0.1, 0.1, 1.0, 1.0}, RobotErrorSigmas{100.0, 0.3, 0.1, 10.0, 10.0}};
}

std::vector<ThreeViewEvent> formation_default_schedule() {
  // (t1, t2, t3): t3 8-12.5 s apart; t2 - t1 = 1.0, 1.5, 0.8, 1.2, 0.7, 1.6, 1.1, 0.9, 1.3 s;
  // t3 - t2 = 2.4, 2.8, 2.2, 3.0, 2.5, 2.3, 2.9, 2.6, 3.1 s.
  return {{8.6, 9.6, 12.0},   {17.2, 18.7, 21.5}, {29.5, 30.3, 32.5}, {39.3, 40.5, 43.5}, {50.8, 51.5, 54.0},
          {58.6, 60.2, 62.5}, {71.5, 72.6, 75.5}, {82.5, 83.4, 86.0}, {90.6, 91.9, 95.0}};
}

double FormationConfig::ahead_of_II(int robot) const {
  if (robot == 0) return lead;
  double a = 0.0;
  for (int k = 2; k <= robot; ++k) a -= followers.at(static_cast<std::size_t>(k - 2)).behind;
  return a;
}

FormationSimulation::FormationSimulation(FormationConfig config, std::uint64_t seed) : cfg_(std::move(config)), seed_(seed) {
  for (int r = 0; r < cfg_.robots(); ++r) {
    models::Rng rng(seed_, static_cast<std::uint64_t>(r), kStreamImuError);
    const RobotErrorSigmas& s = cfg_.sigmas_of(r);
    Vector3d d, b;
    for (int a = 0; a < 3; ++a) d(a) = s.drift_deg_hr * kDegPerHour * rng.normal();
    for (int a = 0; a < 3; ++a) b(a) = s.bias_mg * kMilliG * rng.normal();
    drift_.push_back(d);
    bias_.push_back(b);
  }
  // Ground points along the corridor the robots overfly.
  models::Rng rng(seed_, 0, kStreamScene);
  const double north0 = -400.0 + cfg_.speed * std::min(0.0, cfg_.ahead_of_II(cfg_.robots() - 1)), north1 = cfg_.speed * (cfg_.duration + cfg_.lead) + 400.0, half_width = 450.0;
  const auto n = static_cast<long>(cfg_.landmark_density * (north1 - north0) * 2.0 * half_width);
  landmarks_.reserve(static_cast<std::size_t>(std::max(0L, n)));
  for (long k = 0; k < n; ++k) {
    const double north = rng.uniform(north0, north1), east = rng.uniform(-half_width, half_width);
    landmarks_.emplace_back(north, east, -rng.uniform(0.0, cfg_.relief));
  }
  std::sort(landmarks_.begin(), landmarks_.end(), [](const Vector3d& a, const Vector3d& b) { return a.x() < b.x(); });
}

std::uint64_t FormationSimulation::image_stream(std::size_t event) { return models::streams::noise_stream(kStreamImages, event); }

NavState FormationSimulation::initial_estimate(int robot) const {
  // Initial errors (Table 2): dP, dV, dPsi drawn, the estimate set from the truth by the conventions of inertial.hpp;
  // the estimated drift and bias start at zero, so dd = d, db = b.
  const RobotErrorSigmas& s = cfg_.sigmas_of(robot);
  models::Rng rng(seed_, static_cast<std::uint64_t>(robot), kStreamInitialError);
  const NavState t0 = truth(robot, 0.0);
  Vector3d dP, dV, dPsi;
  for (int a = 0; a < 3; ++a) dP(a) = s.position * rng.normal();
  for (int a = 0; a < 3; ++a) dV(a) = s.velocity * rng.normal();
  for (int a = 0; a < 3; ++a) dPsi(a) = s.attitude_deg * kDeg * rng.normal();
  NavState e;
  e.p = t0.p + dP;
  e.v = t0.v + dV;
  e.euler = euler_of(so3_exp(-dPsi) * dcm_body_to_ned(t0.euler));  // C_true = exp([dPsi]x) C_est
  e.drift.setZero();
  e.bias.setZero();
  return e;
}

ImuReading FormationSimulation::imu_reading(int robot) const {
  // The true body rate is zero and the true specific force -g (level, unaccelerated, flat non-rotating earth).
  ImuReading imu;
  imu.gyro = drift_[static_cast<std::size_t>(robot)];
  imu.accel = Vector3d(0.0, 0.0, -kGravityNed.z()) + bias_[static_cast<std::size_t>(robot)];
  return imu;
}

NavState FormationSimulation::truth(int robot, double t) const {
  NavState x;
  x.p = Vector3d(cfg_.speed * (t + cfg_.ahead_of_II(robot)), 0.0, -cfg_.altitude);
  x.v = Vector3d(cfg_.speed, 0.0, 0.0);
  x.euler.setZero();
  x.drift = drift_[static_cast<std::size_t>(robot)];
  x.bias = bias_[static_cast<std::size_t>(robot)];
  return x;
}

ThreeViewFeatures FormationSimulation::match(const std::array<NavState, 3>& views, double pixel_sigma,
                                             std::uint64_t stream, MatchedIds* ids) {
  models::Rng rng(seed_, 0, stream);
  double lo = views[0].p.x(), hi = lo;
  for (const NavState& v : views) {
    lo = std::min(lo, v.p.x());
    hi = std::max(hi, v.p.x());
  }
  const double reach = 2.0 * cfg_.altitude * std::max(cfg_.camera.width / cfg_.camera.fx, cfg_.camera.height / cfg_.camera.fy);
  auto first = std::lower_bound(landmarks_.begin(), landmarks_.end(), lo - reach,
                                [](const Vector3d& a, double x) { return a.x() < x; });
  std::vector<std::array<Eigen::Vector2d, 3>> all;
  std::vector<std::array<Eigen::Vector2d, 2>> in23, in12;
  MatchedIds id;
  for (auto it = first; it != landmarks_.end() && it->x() <= hi + reach; ++it) {
    std::array<std::optional<Eigen::Vector2d>, 3> px;
    for (int v = 0; v < 3; ++v) px[static_cast<std::size_t>(v)] = cfg_.camera.project(views[static_cast<std::size_t>(v)], *it);
    const long landmark = static_cast<long>(it - landmarks_.begin());
    if (px[0] && px[1] && px[2]) {
      all.push_back({*px[0], *px[1], *px[2]});
      id.in_all.push_back(landmark);
    } else if (px[1] && px[2]) {
      in23.push_back({*px[1], *px[2]});
      id.in_23.push_back(landmark);
    } else if (px[0] && px[1]) {
      in12.push_back({*px[0], *px[1]});
      id.in_12.push_back(landmark);
    }
  }
  // A random subset of each kind (partial Fisher-Yates), then the pixel noise of every view of every chosen feature.
  const auto choose = [&rng](auto& v, std::vector<long>& vid, int max) {
    const std::size_t m = std::min(v.size(), static_cast<std::size_t>(std::max(0, max)));
    for (std::size_t k = 0; k < m; ++k) {
      const std::size_t j = k + rng.index(v.size() - k);
      std::swap(v[k], v[j]);
      std::swap(vid[k], vid[j]);
    }
    v.resize(m);
    vid.resize(m);
  };
  choose(all, id.in_all, cfg_.max_in_all);
  choose(in23, id.in_23, cfg_.max_in_23);
  choose(in12, id.in_12, cfg_.max_in_12);
  const auto noisy = [&](auto& v) {
    for (auto& f : v)
      for (auto& uv : f) uv += pixel_sigma * Eigen::Vector2d(rng.normal(), rng.normal());
  };
  noisy(all);
  noisy(in23);
  noisy(in12);
  ThreeViewFeatures out;
  out.in_all = std::move(all);
  out.in_23 = std::move(in23);
  out.in_12 = std::move(in12);
  if (ids) *ids = std::move(id);
  return out;
}

FormationRun FormationSimulation::run(double sample_every) {
  if (!cfg_.followers.empty()) throw std::invalid_argument("formation: run() is the two-robot study; followers run as a team of nodes");
  for (const ThreeViewEvent& e : cfg_.schedule)
    if (e.updated != 1 || e.partner != 0)
      throw std::invalid_argument("formation: run() updates robot II with robot I's images only");
  const double rate = cfg_.imu_rate, dt = 1.0 / rate;
  const long K = std::lround(cfg_.duration * rate);
  const auto step_of = [rate](double t) { return std::lround(t * rate); };
  struct Event {
    long s1, s2, s3;
  };
  std::vector<Event> events;
  std::set<long> images[2];
  for (const ThreeViewEvent& e : cfg_.schedule) {
    const Event ev{step_of(e.t1), step_of(e.t2), step_of(e.t3)};
    if (!(0 < ev.s1 && ev.s1 < ev.s2 && ev.s2 < ev.s3 && ev.s3 <= K)) {
      throw std::invalid_argument("formation: an event needs 0 < t1 < t2 < t3 <= duration on the IMU grid");
    }
    if (!events.empty() && ev.s3 <= events.back().s3) throw std::invalid_argument("formation: events must be in t3 order");
    events.push_back(ev);
    images[0].insert(ev.s1);
    images[0].insert(ev.s2);
    images[1].insert(ev.s3);
  }
  std::set<long> sample_steps{0, K};
  if (sample_every > 0.0)
    for (long s = step_of(sample_every); s < K; s += std::max(1L, step_of(sample_every))) sample_steps.insert(s);

  // Initial errors (Table 2): dP, dV, dPsi drawn, the estimate set from the truth by the conventions of inertial.hpp;
  // the estimated drift and bias start at zero, so dd = d, db = b.
  std::array<InsTrack, 2> robots;
  CooperativeGraph graph(ErrorIndex::kDim);
  std::array<ImuReading, 2> imu;
  for (int r = 0; r < 2; ++r) {
    const auto ri = static_cast<std::size_t>(r);
    robots[ri].est = initial_estimate(r);
    robots[ri].P = cfg_.sigmas[ri].covariance();
    robots[ri].mark(0);
    graph.add_thread(r, 0.0, robots[ri].P);
    imu[ri] = imu_reading(r);
  }
  NavState ins_II = robots[1].est;  // robot II's INS had it never been updated
  std::optional<FixedLagSmoother> smoother;
  if (cfg_.cross == CrossCovarianceUse::kFixedLagSmoother) {
    if (cfg_.linear_measurement != 0 || cfg_.iterations != 1)
      throw std::invalid_argument("formation: the fixed-lag smoother is a plain EKF (no iterations, no linear_measurement diagnostics)");
    smoother.emplace(std::vector<NavState>{robots[0].est, robots[1].est}, std::vector<Matrix15d>{robots[0].P, robots[1].P},
                     cfg_.smoother_window);
  }

  FormationRun out;
  const auto sample = [&](long k, bool after_update) {
    FormationSample s;
    s.time = static_cast<double>(k) * dt;
    s.after_update = after_update;
    for (int r = 0; r < 2; ++r) {
      const auto ri = static_cast<std::size_t>(r);
      s.error[ri] = error_state(robots[ri].est, truth(r, s.time));
      s.P[ri] = robots[ri].P;
    }
    s.inertial_error_II = error_state(ins_II, truth(1, s.time));
    out.samples.push_back(s);
  };


  // Section 7.3: the three-view measurement (79)-(89) of robot I's clones at t1, t2 and robot II's current state is
  // one EKF update of the augmented state (61)-(62), which corrects both robots (and every clone).
  const auto smoother_update = [&](const Event& ev, std::size_t index, long k) {
    sample(k, false);
    FormationUpdateRecord rec;
    rec.t1 = static_cast<double>(ev.s1) * dt;
    rec.t2 = static_cast<double>(ev.s2) * dt;
    rec.t3 = static_cast<double>(ev.s3) * dt;
    rec.error_before = error_state(robots[1].est, truth(1, rec.t3));
    const std::array<NavState, 3> true_views{truth(0, rec.t1), truth(0, rec.t2), truth(1, rec.t3)};
    const ThreeViewFeatures features = match(true_views, cfg_.pixel_sigma, image_stream(index));
    rec.n123 = static_cast<int>(features.in_all.size());
    rec.n23 = static_cast<int>(features.in_23.size());
    rec.n12 = static_cast<int>(features.in_12.size());
    // The blocks of the three views: robot I's clones at t1, t2 (throws if the lag does not reach them), robot II now.
    const std::array<int, 3> blk{smoother->clone_block(0, ev.s1), smoother->clone_block(0, ev.s2), smoother->current_block(1)};
    const auto nav_of = [&](int b) { return smoother->blocks()[static_cast<std::size_t>(b)].nav; };
    const std::array<NavState, 3> at{nav_of(blk[0]), nav_of(blk[1]), nav_of(blk[2])};
    const double s2 = cfg_.pixel_sigma * cfg_.pixel_sigma;
    const auto terms_of = [&](const ThreeViewLinearization& lin) {
      std::vector<FixedLagSmoother::Term> terms;
      for (std::size_t v = 0; v < 3; ++v) terms.push_back({blk[v], lin.H[v]});
      return terms;
    };
    const ThreeViewLinearization lin = linearize_three_view(at, cfg_.camera, features);
    const MatrixXd DRDt = s2 * lin.D * lin.D.transpose();
    Eigen::VectorXd bias;
    if (cfg_.bias_compensation) {
      // The errors-in-variables mean of K z (see the graph path below), here for the gain of the whole augmented
      // state, at the solutions the uncompensated correction would give (as the graph path takes robot II's).
      const MatrixXd& P = smoother->covariance();
      const MatrixXd K0 = smoother_gain(P, terms_of(lin), DRDt);
      const Eigen::VectorXd dX0 = K0 * lin.z;
      std::array<NavState, 3> at_c;
      for (std::size_t v = 0; v < 3; ++v) at_c[v] = FixedLagSmoother::corrected(at[v], dX0.segment<15>(15 * blk[v]));
      bias = smoother_bias_mean(P, blk, at_c, cfg_.camera, features, s2);
      rec.bias_compensation = bias.segment<15>(15 * blk[2]);
    }
    {
      const MatrixXd& P = smoother->covariance();
      MatrixXd Pz = DRDt;
      for (std::size_t i = 0; i < 3; ++i)
        for (std::size_t j = 0; j < 3; ++j) Pz += lin.H[i] * P.block(15 * blk[i], 15 * blk[j], 15, 15) * lin.H[j].transpose();
      rec.innovation_nis = lin.z.dot(Pz.ldlt().solve(lin.z));
    }
    const Eigen::VectorXd dX = smoother->update(lin.z, terms_of(lin), DRDt, bias);
    rec.correction = dX.segment<15>(15 * smoother->current_block(1));
    rec.correction_I = dX.segment<15>(15 * smoother->current_block(0));
    for (int r = 0; r < 2; ++r) {
      robots[static_cast<std::size_t>(r)].est = smoother->current(r);
      robots[static_cast<std::size_t>(r)].P = smoother->current_covariance(r);
    }
    rec.error_after = error_state(robots[1].est, truth(1, rec.t3));
    out.updates.push_back(rec);
    sample(k, true);
  };

  std::size_t next_event = 0;
  long last_node_II = 0;
  Vector15d last_error_II = error_state(robots[1].est, truth(1, 0.0));
  for (long k = 0;; ++k) {
    if (k > 0) {
      if (images[0].count(k)) robots[0].mark(k);
      if (images[1].count(k)) robots[1].mark(k);
      for (int r = 0; r < 2; ++r)
        if (smoother && images[r].count(k)) smoother->clone(r, k);
    }
    const bool update_now = next_event < events.size() && events[next_event].s3 == k;
    if (update_now && smoother) {
      smoother_update(events[next_event], next_event, k);
    } else if (update_now && cfg_.cross != CrossCovarianceUse::kInertialOnly) {
      const Event& ev = events[next_event];
      sample(k, false);
      FormationUpdateRecord rec;
      rec.t1 = static_cast<double>(ev.s1) * dt;
      rec.t2 = static_cast<double>(ev.s2) * dt;
      rec.t3 = static_cast<double>(ev.s3) * dt;
      rec.error_before = error_state(robots[1].est, truth(1, rec.t3));
      // The error model's own prediction of that error: the transition (22) from robot II's previous node applied
      // to the error it had there (a check of Phi, composed over the IMU steps flown, against the INS).
      rec.predicted_before = robots[1].transition(last_node_II, ev.s3) * last_error_II;
      // The images: robot I's at t1, t2 (its navigation solution then), robot II's now; features by identity.
      const std::array<NavState, 3> true_views{truth(0, rec.t1), truth(0, rec.t2), truth(1, rec.t3)};
      const ThreeViewFeatures features =
          match(true_views, cfg_.pixel_sigma, image_stream(next_event));
      rec.n123 = static_cast<int>(features.in_all.size());
      rec.n23 = static_cast<int>(features.in_23.size());
      rec.n12 = static_cast<int>(features.in_12.size());
      // Inputs of (23): robot II's information set now (q, the updated one), robot I's at t1 and t2, each with its
      // H_i and the D_i, R_i of the pixels of its own image. The graph nodes and cross-covariances do not depend on
      // the linearization point.
      const std::array<NodeId, 3> nodes{information_set(graph, 1, robots[1], ev.s3), information_set(graph, 0, robots[0], ev.s1),
                                        information_set(graph, 0, robots[0], ev.s2)};
      std::vector<MatrixXd> P(3);
      for (std::size_t i = 0; i < 3; ++i) P[i] = graph.covariance(nodes[i]);
      std::vector<std::vector<MatrixXd>> cross(3, std::vector<MatrixXd>(3, MatrixXd::Zero(15, 15)));
      if (cfg_.cross == CrossCovarianceUse::kGraph) {
        for (std::size_t i = 0; i < 3; ++i)
          for (std::size_t j = i + 1; j < 3; ++j) {
            cross[i][j] = graph.cross_covariance(nodes[i], nodes[j]);
            cross[j][i] = cross[i][j].transpose();
          }
      }
      // (87)-(89) linearized at robot I's solutions at t1, t2 and robot II's; the gain for robot II alone (76)-(78).
      ThreeViewTruth tv{true_views, {}};
      if (cfg_.linear_measurement >= 3) tv.clean = match(true_views, 0.0, image_stream(next_event));
      const ThreeViewUpdate u = three_view_update(nodes, P, cross, {robots[0].at(ev.s1).nav, robots[0].at(ev.s2).nav},
                                                  robots[1].est, features, three_view_options(cfg_), &tv);
      rec.iterations = u.iterations;
      rec.bias_compensation = u.bias_compensation;
      const Vector15d dX = u.correction;
      // The posterior relation (23)-(24) with the last linearization and gain into the graph.
      const NodeId post = graph.add_update(0, u.inputs, u.K, cross);
      rec.innovation_nis = u.innovation_nis;
      rec.correction = dX;
      NavState& e = robots[1].est;
      e = corrected_solution(e, dX);
      robots[1].P = graph.covariance(post);
      rec.error_after = error_state(e, truth(1, rec.t3));
      last_node_II = ev.s3;
      last_error_II = rec.error_after;
      out.updates.push_back(rec);
      sample(k, true);
    } else if (sample_steps.count(k) || update_now) {
      sample(k, false);
    }
    if (update_now) ++next_event;
    if (k == K) break;
    for (std::size_t r = 0; r < 2; ++r) {
      const Matrix15d Phi = robots[r].propagate(imu[r], dt);
      if (smoother) smoother->propagate(static_cast<int>(r), Phi, robots[r].est);
    }
    ins_II = strapdown_step(ins_II, imu[1], dt);
  }
  return out;
}

std::vector<FormationRow> summarize(const std::vector<FormationRun>& runs) {
  std::vector<FormationRow> rows;
  if (runs.empty()) return rows;
  const std::size_t m = runs.front().samples.size();
  for (const FormationRun& r : runs)
    if (r.samples.size() != m) throw std::invalid_argument("summarize: the runs have different samplings");
  const double n = static_cast<double>(runs.size());
  for (std::size_t k = 0; k < m; ++k) {
    FormationRow row;
    row.time = runs.front().samples[k].time;
    row.after_update = runs.front().samples[k].after_update;
    row.runs = static_cast<int>(runs.size());
    Vector15d mean = Vector15d::Zero(), mean_I = Vector15d::Zero(), mean_ins = Vector15d::Zero(), var_P = Vector15d::Zero(),
              var_P_I = Vector15d::Zero();
    for (const FormationRun& r : runs) {
      const FormationSample& s = r.samples[k];
      mean += s.error[1] / n;
      mean_I += s.error[0] / n;
      mean_ins += s.inertial_error_II / n;
      var_P += s.P[1].diagonal() / n;
      const Vector3d e = s.error[1].segment<3>(I::kP);
      row.nees_p_II += e.dot(s.P[1].block<3, 3>(I::kP, I::kP).ldlt().solve(e)) / n;
      const Vector3d e_I = s.error[0].segment<3>(I::kP);
      row.nees_p_I += e_I.dot(s.P[0].block<3, 3>(I::kP, I::kP).ldlt().solve(e_I)) / n;
      var_P_I += s.P[0].diagonal() / n;
    }
    Vector15d var = Vector15d::Zero(), var_I = Vector15d::Zero(), var_ins = Vector15d::Zero();
    const double dof = std::max(1.0, n - 1.0);
    for (const FormationRun& r : runs) {
      const FormationSample& s = r.samples[k];
      var += (s.error[1] - mean).cwiseAbs2() / dof;
      var_I += (s.error[0] - mean_I).cwiseAbs2() / dof;
      var_ins += (s.inertial_error_II - mean_ins).cwiseAbs2() / dof;
    }
    row.mean_p_II = mean.segment<3>(I::kP);
    row.sigma_p_II = var.segment<3>(I::kP).cwiseSqrt();
    row.filter_p_II = var_P.segment<3>(I::kP).cwiseSqrt();
    row.mean_v_II = mean.segment<3>(I::kV);
    row.sigma_v_II = var.segment<3>(I::kV).cwiseSqrt();
    row.filter_v_II = var_P.segment<3>(I::kV).cwiseSqrt();
    row.mean_p_I = mean_I.segment<3>(I::kP);
    row.sigma_p_I = var_I.segment<3>(I::kP).cwiseSqrt();
    row.sigma_v_I = var_I.segment<3>(I::kV).cwiseSqrt();
    row.sigma_p_ins_II = var_ins.segment<3>(I::kP).cwiseSqrt();
    row.sigma_psi_II = var.segment<3>(I::kPsi).cwiseSqrt();
    row.filter_psi_II = var_P.segment<3>(I::kPsi).cwiseSqrt();
    row.sigma_b_II = var.segment<3>(I::kB).cwiseSqrt();
    row.filter_b_II = var_P.segment<3>(I::kB).cwiseSqrt();
    row.filter_v_I = var_P_I.segment<3>(I::kV).cwiseSqrt();
    rows.push_back(row);
  }
  return rows;
}

}  // namespace coopnav::graph
