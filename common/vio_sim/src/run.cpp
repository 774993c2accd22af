#include "coopnav/vio_sim/run.hpp"

#include <cmath>

#include "coopnav/protocol/msckf_node.hpp"
#include "coopnav/protocol/team_runner.hpp"

namespace coopnav::vio_sim {

using namespace coopnav::vio;

void calibration_error(const State& s, const CameraCalib& truth, CalibVector& err, CalibVector& sigma) {
  const CameraCalib& c = s.cams.at(0);
  err(0) = truth.t_offset - c.t_offset;
  err.segment<3>(1) = jpl_error(truth.q_C_I, c.q_C_I);
  err.segment<3>(4) = truth.p_C_I - c.p_C_I;
  err.segment<8>(7) = truth.zeta - c.zeta;
  sigma.setZero();
  const Eigen::VectorXd d = s.P.diagonal().cwiseMax(0.0).cwiseSqrt();
  if (s.time_offset_index(0) >= 0) sigma(0) = d(s.time_offset_index(0));
  if (s.extrinsics_index(0) >= 0) sigma.segment<6>(1) = d.segment<6>(s.extrinsics_index(0));
  if (s.intrinsics_index(0) >= 0) sigma.segment<8>(7) = d.segment<8>(s.intrinsics_index(0));
}

RunRecord FrameEvaluator::record(int frame, const State& s, const FrameResult& fr) const {
  const auto to_hamilton = [](const JplQuat& q_I_G) {
    return Eigen::Quaterniond(jpl_to_rot(q_I_G).transpose());  // R_G_I
  };
  const TruthState tr = sim_->truth(s.time);
  const Eigen::Vector3d e_th = orientation_error(tr.imu, s.imu);
  const Eigen::Vector3d e_p = tr.imu.p_G_I - s.imu.p_G_I;
  RunRecord r;
  r.frame = frame;
  r.t = s.time;
  r.ms_propagation = fr.t_propagation_ms;
  r.ms_update = fr.t_update_ms;
  r.ms_marginalization = fr.t_marginalization_ms;
  r.p_est = s.imu.p_G_I;
  r.p_true = tr.imu.p_G_I;
  r.q_est = to_hamilton(s.imu.q_I_G);
  r.q_true = to_hamilton(tr.imu.q_I_G);
  calibration_error(s, sim_->config().camera, r.calib_err, r.calib_sigma);
  r.ori_err_deg = e_th.norm() * 180.0 / M_PI;
  r.pos_err_m = e_p.norm();
  const Eigen::Matrix3d P_th = s.P.block<3, 3>(State::kTheta, State::kTheta);
  const Eigen::Matrix3d P_p = s.P.block<3, 3>(State::kPos, State::kPos);
  r.nees_ori = e_th.dot(P_th.ldlt().solve(e_th));
  r.nees_pos = e_p.dot(P_p.ldlt().solve(e_p));
  r.pos_sigma_m = std::sqrt(P_p.trace());
  r.features_used = fr.msckf.features_used;
  r.features_rejected = fr.msckf.rejected_chi2 + fr.msckf.rejected_triangulation;
  r.features_rejected_chi2 = fr.msckf.rejected_chi2;
  r.zupt = fr.zupt;
  return r;
}

RunResult summarize(std::vector<RunRecord> records, const State& final_state) {
  RunResult res{std::move(records), 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, final_state};
  double so = 0, sp = 0, no = 0, np = 0;
  for (const auto& r : res.records) {
    so += r.ori_err_deg * r.ori_err_deg;
    sp += r.pos_err_m * r.pos_err_m;
    no += r.nees_ori;
    np += r.nees_pos;
    res.ms_propagation += r.ms_propagation;
    res.ms_update += r.ms_update;
    res.ms_marginalization += r.ms_marginalization;
    res.zupt_frames += r.zupt ? 1 : 0;
    res.features_used += r.features_used;
    res.features_rejected_chi2 += r.features_rejected_chi2;
  }
  const double n = std::max<double>(1.0, static_cast<double>(res.records.size()));
  res.rmse_ori_deg = std::sqrt(so / n);
  res.rmse_pos_m = std::sqrt(sp / n);
  res.mean_nees_ori = no / n;
  res.mean_nees_pos = np / n;
  res.ms_propagation /= n;
  res.ms_update /= n;
  res.ms_marginalization /= n;
  return res;
}

std::vector<data::VisualInertialFrame> visual_inertial_frames(const VioSimulator& sim) {
  std::vector<data::VisualInertialFrame> out;
  const auto& imu = sim.imu();
  std::size_t next = 0;
  for (std::size_t k = 0; k < sim.frames().size(); ++k) {
    data::VisualInertialFrame f;
    f.image = sim.frames()[k];
    const bool last = k + 1 == sim.frames().size();
    while (next < imu.size() && (last || imu[next].t <= f.image.t_cam + kImuArrival)) f.imu.push_back(imu[next++]);
    out.push_back(std::move(f));
  }
  return out;
}

RunResult run_vio(const VioSimulator& sim, const VioOptions& options, const State& initial,
                  const FrameCallback& on_frame) {
  data::RunInput in;
  const int id = sim.config().robot_id;
  const auto e0 = protocol::imu_estimate(initial, 0);
  in.robots.push_back({id, nullptr, e0.x, e0.P});
  in.vio_robots.emplace(id, data::VioRobot{id, initial, options});
  in.frames[id] = visual_inertial_frames(sim);
  in.team.members.push_back({id, vio::State::kImuSize});
  in.description.state_dims[static_cast<std::uint32_t>(id)] = vio::State::kImuSize;
  const FrameEvaluator evaluate(sim);
  std::vector<RunRecord> records;
  State final_state = initial;
  const long last_step = static_cast<long>(in.frames[id].size());
  protocol::run_team_in_process(in, protocol::algorithm("msckf"), {}, [&](int, const protocol::AgentNode& node) {
    const auto& msckf = dynamic_cast<const protocol::VioNode&>(node);
    if (msckf.last_frame()) {
      records.push_back(evaluate.record(static_cast<int>(msckf.step() - 1), msckf.state(), *msckf.last_frame()));
      if (on_frame) on_frame(records.back(), msckf.state());
    }
    if (msckf.step() == last_step) final_state = msckf.state();
  });
  return summarize(std::move(records), final_state);
}

}  // namespace coopnav::vio_sim
