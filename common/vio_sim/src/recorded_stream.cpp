#include "coopnav/vio_sim/recorded_stream.hpp"

#include <chrono>
#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

#include "coopnav/eval_run/run_dir.hpp"
#include "coopnav/protocol/msckf_node.hpp"
#include "coopnav/protocol/team_runner.hpp"
#include "coopnav/vio_sim/vio_simulator.hpp"

namespace coopnav::vio_sim {

using datasets::OpenVinsStream;

vio::VioOptions stream_vio_options(const OpenVinsStream& stream) {
  vio::VioOptions o;
  o.noise = stream.calibration.imu_noise;
  o.max_clones = 12;
  o.msckf.use_fej = true;
  o.msckf.pixel_sigma = stream.calibration.pixel_sigma;
  o.msckf.chi2_confidence = 0.95;
  o.msckf.chi2_multiplier = 1.0;
  o.zupt.enabled = false;
  return o;
}

vio::State stream_initial_state(const OpenVinsStream& stream, bool online_calibration) {
  // Fixed: no calibration block, camera.yaml's calibration is held fixed, as OpenVINS ran.
  const std::vector<vio::CameraOptions> cam_options(
      stream.calibration.cams.size(),
      online_calibration ? vio::CameraOptions{false, true, true} : vio::CameraOptions{false, false, false});
  vio::State s(stream.initial.t, stream.initial.imu, stream.calibration.cams, cam_options);
  s.imu_fej = s.imu;
  // The README's order [theta p v bg ba] is coopnav's IMU error state (vio/state.hpp), theta the same JPL dtheta.
  s.P.setZero();
  s.P.topLeftCorner<vio::State::kImuSize, vio::State::kImuSize>() = stream.initial_variance.asDiagonal();
  if (online_calibration) {
    const InitialSigmas g;  // coopnav's default calibration prior (as make_initial_state), at the true values
    const auto var = [&](int i, int n, double sigma) {
      for (int k = 0; k < n; ++k) s.P(i + k, i + k) = sigma * sigma;
    };
    for (int c = 0; c < s.num_cams(); ++c) {
      if (s.time_offset_index(c) >= 0) var(s.time_offset_index(c), 1, g.t_offset);
      if (s.extrinsics_index(c) >= 0) {
        var(s.extrinsics_index(c), 3, g.ext_theta);
        var(s.extrinsics_index(c) + 3, 3, g.ext_pos);
      }
      if (s.intrinsics_index(c) >= 0) {
        var(s.intrinsics_index(c), 2, g.focal);
        var(s.intrinsics_index(c) + 2, 2, g.center);
        var(s.intrinsics_index(c) + 4, 4, g.dist);
      }
    }
  }
  return s;
}

data::RunInput stream_run_input(const OpenVinsStream& stream, int id, bool online_calibration) {
  const vio::State initial = stream_initial_state(stream, online_calibration);
  data::RunInput in;
  const auto e0 = protocol::imu_estimate(initial, 0);
  in.robots.push_back({id, nullptr, e0.x, e0.P});
  in.vio_robots.emplace(id, data::VioRobot{id, initial, stream_vio_options(stream)});
  in.team.members.push_back({id, vio::State::kImuSize});
  in.description.state_dims[static_cast<std::uint32_t>(id)] = vio::State::kImuSize;
  auto& frames = in.frames[id];
  std::size_t next = 0;
  for (std::size_t k = 0; k < stream.frames.size(); ++k) {
    data::VisualInertialFrame f;
    f.image = stream.camera_frame(k);
    const bool last = k + 1 == stream.frames.size();
    while (next < stream.imu.size() && (last || stream.imu[next].t <= f.image.t_cam + kStreamImuArrival)) {
      f.imu.push_back(stream.imu[next++]);
    }
    frames.push_back(std::move(f));
  }
  return in;
}

namespace {

PoseWithCovariance pose_of(const vio::State& s) {
  PoseWithCovariance p;
  p.t = s.time;
  p.q_I_G = s.imu.q_I_G;
  p.p_G_I = s.imu.p_G_I;
  p.P_theta = s.P.block<3, 3>(vio::State::kTheta, vio::State::kTheta);
  p.P_pos = s.P.block<3, 3>(vio::State::kPos, vio::State::kPos);
  return p;
}

}  // namespace

StreamRunResult run_stream(const OpenVinsStream& stream, const std::function<void(const StreamFrameRecord&)>& on_frame,
                           bool online_calibration) {
  const int id = 1;
  const data::RunInput in = stream_run_input(stream, id, online_calibration);
  StreamRunResult out;
  out.records.reserve(stream.frames.size());
  const auto t0 = std::chrono::steady_clock::now();
  protocol::run_team_in_process(in, protocol::algorithm("msckf"), {}, [&](int, const protocol::AgentNode& node) {
    const auto& msckf = dynamic_cast<const protocol::VioNode&>(node);
    if (!msckf.last_frame()) return;  // an image at or before the initial time
    StreamFrameRecord r;
    r.frame = static_cast<int>(msckf.step() - 1);
    r.pose = pose_of(msckf.state());
    const auto e = protocol::imu_estimate(msckf.state(), msckf.step());
    r.x = e.x;
    r.P = e.P;
    r.result = *msckf.last_frame();
    out.records.push_back(std::move(r));
    if (on_frame) on_frame(out.records.back());
  });
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

std::vector<PoseWithCovariance> openvins_poses(const OpenVinsStream& stream) {
  std::vector<PoseWithCovariance> out;
  out.reserve(stream.openvins.size());
  for (const auto& e : stream.openvins) out.push_back({e.t, e.imu.q_I_G, e.imu.p_G_I, e.P_theta, e.P_pos});
  return out;
}

std::vector<PoseWithCovariance> read_state_csv_poses(const std::filesystem::path& path) {
  std::vector<PoseWithCovariance> out;
  for (const auto& row : eval_run::read_state_csv(path)) {
    if (row.x.size() < 6 || row.P.rows() < 6) {
      throw std::runtime_error(path.string() + ":" + std::to_string(row.line) +
                               ": expected a visual-inertial state (x = [Log(R_G_I) p v bg ba]), got " +
                               std::to_string(row.x.size()) + " components");
    }
    PoseWithCovariance p;
    p.t = row.t;
    p.q_I_G = vio::rot_to_jpl(vio::exp_so3(row.x.head<3>()).transpose());  // x holds Log(R_G_I)
    p.p_G_I = row.x.segment<3>(3);
    p.P_theta = row.P.block<3, 3>(0, 0);
    p.P_pos = row.P.block<3, 3>(3, 3);
    out.push_back(p);
  }
  return out;
}

TrajectoryEvaluation evaluate_trajectory(const std::vector<PoseWithCovariance>& estimates,
                                         const std::vector<datasets::StreamState>& truth, double time_tolerance) {
  std::map<double, const datasets::StreamState*> by_time;
  for (const auto& g : truth) by_time[g.t] = &g;
  TrajectoryEvaluation ev;
  double so = 0, sp = 0, no = 0, np = 0, sy = 0;
  for (const auto& e : estimates) {
    // The truth row nearest in time (the files write the same stamps; state.csv at %.17g, the CSVs in decimals).
    auto it = by_time.lower_bound(e.t - time_tolerance);
    if (it == by_time.end() || std::abs(it->first - e.t) > time_tolerance) {
      throw std::invalid_argument("no ground truth within " + std::to_string(time_tolerance) +
                                  " s of the estimate at t=" + std::to_string(e.t));
    }
    const auto& g = *it->second;
    FrameError f;
    f.t = e.t;
    f.e_theta = vio::jpl_error(g.imu.q_I_G, e.q_I_G);
    f.e_p = g.imu.p_G_I - e.p_G_I;
    f.ori_err_deg = f.e_theta.norm() * 180.0 / M_PI;
    f.pos_err_m = f.e_p.norm();
    // e_theta is in the IMU frame; R_I_G^T turns it into G, where its z component is the rotation about gravity.
    const double yaw = (vio::jpl_to_rot(g.imu.q_I_G).transpose() * f.e_theta).z();
    f.yaw_err_deg = yaw * 180.0 / M_PI;
    f.tilt_err_deg = std::sqrt(std::max(0.0, f.e_theta.squaredNorm() - yaw * yaw)) * 180.0 / M_PI;
    f.nees_ori = eval::nees(f.e_theta, e.P_theta);
    f.nees_pos = eval::nees(f.e_p, e.P_pos);
    f.sigma_theta = e.P_theta.diagonal().cwiseMax(0.0).cwiseSqrt();
    f.sigma_p = e.P_pos.diagonal().cwiseMax(0.0).cwiseSqrt();
    so += f.ori_err_deg * f.ori_err_deg;
    sp += f.pos_err_m * f.pos_err_m;
    sy += f.yaw_err_deg * f.yaw_err_deg;
    no += f.nees_ori;
    np += f.nees_pos;
    ev.frames.push_back(f);
  }
  if (ev.frames.empty()) throw std::invalid_argument("no estimates to evaluate");
  const double n = static_cast<double>(ev.frames.size());
  ev.rmse_ori_deg = std::sqrt(so / n);
  ev.rmse_pos_m = std::sqrt(sp / n);
  ev.rmse_yaw_deg = std::sqrt(sy / n);
  ev.rmse_tilt_deg = std::sqrt(std::max(0.0, so - sy) / n);
  ev.anees_ori = no / n;
  ev.anees_pos = np / n;
  ev.bounds = eval::anees_bounds(3, 1);
  return ev;
}

EvaluationMean mean_evaluation(const std::vector<TrajectoryEvaluation>& runs) {
  EvaluationMean m;
  m.runs = static_cast<int>(runs.size());
  if (runs.empty()) return m;
  for (const auto& r : runs) {
    m.rmse_ori_deg += r.rmse_ori_deg;
    m.rmse_pos_m += r.rmse_pos_m;
    m.rmse_yaw_deg += r.rmse_yaw_deg;
    m.rmse_tilt_deg += r.rmse_tilt_deg;
    m.anees_ori += r.anees_ori;
    m.anees_pos += r.anees_pos;
  }
  const double n = static_cast<double>(runs.size());
  m.rmse_ori_deg /= n, m.rmse_pos_m /= n, m.anees_ori /= n, m.anees_pos /= n;
  m.rmse_yaw_deg /= n, m.rmse_tilt_deg /= n;
  m.bounds = eval::anees_bounds(3, m.runs);
  return m;
}

}  // namespace coopnav::vio_sim
