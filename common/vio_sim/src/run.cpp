#include "coopnav/vio_sim/run.hpp"

#include <cmath>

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

RunResult run_vio(const VioSimulator& sim, const VioOptions& options, const State& initial,
                  const FrameCallback& on_frame) {
  VioEstimator est(options, initial);
  RunResult res{{}, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, initial};
  const auto& imu = sim.imu();
  std::size_t next_imu = 0;
  int frames = 0;
  const auto to_hamilton = [](const JplQuat& q_I_G) {
    return Eigen::Quaterniond(jpl_to_rot(q_I_G).transpose());  // R_G_I
  };
  for (std::size_t fi = 0; fi < sim.frames().size(); ++fi) {
    const auto& frame = sim.frames()[fi];
    const double t_need = frame.t_cam + est.state().cams[frame.cam].t_offset;
    if (t_need <= initial.time) continue;
    while (next_imu < imu.size() && imu[next_imu].t <= t_need + 0.02) est.feed_imu(imu[next_imu++]);
    const FrameResult fr = est.feed_frame(frame);
    const State& s = est.state();
    ++frames;
    res.ms_propagation += fr.t_propagation_ms;
    res.ms_update += fr.t_update_ms;
    res.ms_marginalization += fr.t_marginalization_ms;
    res.features_used += fr.msckf.features_used;
    res.features_rejected_chi2 += fr.msckf.rejected_chi2;
    res.zupt_frames += fr.zupt ? 1 : 0;
    const TruthState tr = sim.truth(s.time);
    const Eigen::Vector3d e_th = orientation_error(tr.imu, s.imu);
    const Eigen::Vector3d e_p = tr.imu.p_G_I - s.imu.p_G_I;
    RunRecord r;
    r.frame = static_cast<int>(fi);
    r.t = s.time;
    r.ms_propagation = fr.t_propagation_ms;
    r.ms_update = fr.t_update_ms;
    r.ms_marginalization = fr.t_marginalization_ms;
    r.p_est = s.imu.p_G_I;
    r.p_true = tr.imu.p_G_I;
    r.q_est = to_hamilton(s.imu.q_I_G);
    r.q_true = to_hamilton(tr.imu.q_I_G);
    calibration_error(s, sim.config().camera, r.calib_err, r.calib_sigma);
    r.ori_err_deg = e_th.norm() * 180.0 / M_PI;
    r.pos_err_m = e_p.norm();
    const Eigen::Matrix3d P_th = s.P.block<3, 3>(State::kTheta, State::kTheta);
    const Eigen::Matrix3d P_p = s.P.block<3, 3>(State::kPos, State::kPos);
    r.nees_ori = e_th.dot(P_th.ldlt().solve(e_th));
    r.nees_pos = e_p.dot(P_p.ldlt().solve(e_p));
    r.pos_sigma_m = std::sqrt(P_p.trace());
    r.features_used = fr.msckf.features_used;
    r.features_rejected = fr.msckf.rejected_chi2 + fr.msckf.rejected_triangulation;
    r.zupt = fr.zupt;
    if (on_frame) on_frame(r, s);
    res.records.push_back(r);
  }
  double so = 0, sp = 0, no = 0, np = 0;
  for (const auto& r : res.records) {
    so += r.ori_err_deg * r.ori_err_deg;
    sp += r.pos_err_m * r.pos_err_m;
    no += r.nees_ori;
    np += r.nees_pos;
  }
  const double n = std::max<double>(1.0, static_cast<double>(res.records.size()));
  res.rmse_ori_deg = std::sqrt(so / n);
  res.rmse_pos_m = std::sqrt(sp / n);
  res.mean_nees_ori = no / n;
  res.mean_nees_pos = np / n;
  const double nf = std::max(1, frames);
  res.ms_propagation /= nf;
  res.ms_update /= nf;
  res.ms_marginalization /= nf;
  res.final_state = est.state();
  return res;
}

}  // namespace coopnav::vio_sim
