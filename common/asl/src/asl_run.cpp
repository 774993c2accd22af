// The run of an ASL input through the team runner, and its evaluation (asl_run.hpp).
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "coopnav/asl/asl_run.hpp"
#include "coopnav/eval/metrics.hpp"
#include "coopnav/protocol/msckf_node.hpp"
#include "coopnav/protocol/team_runner.hpp"
#include "coopnav/vio/quat.hpp"

namespace coopnav::asl {

namespace {

constexpr double kDeg = 180.0 / 3.14159265358979323846;

eval::Pose3 pose_of(const vio::ImuState& s) {
  eval::Pose3 p;
  p.p_G_I = s.p_G_I;
  p.q_G_I = Eigen::Quaterniond(vio::jpl_to_rot(s.q_I_G).transpose());
  return p;
}

}  // namespace

AslRunResult run_asl(const AslInput& input, const std::string& algorithm,
                     const std::function<void(int, const AslFrameRecord&)>& on_frame) {
  const auto a = protocol::algorithm(algorithm);
  if (a.name() != "msckf" && input.run.vio_robots.size() < 2) {
    throw std::invalid_argument(algorithm + " is cooperative: it needs two robots (cam0 and cam1)");
  }
  const auto& seq = input.sequence;
  const Eigen::Isometry3d T_B_I(seq.imu.T_B_S);
  AslRunResult out;
  out.algorithm = a.name();
  const auto t0 = std::chrono::steady_clock::now();
  protocol::run_team_in_process(input.run, a, {}, [&](int id, const protocol::AgentNode& node) {
    const auto& vio_node = dynamic_cast<const protocol::VioNode&>(node);
    if (!vio_node.last_frame()) return;  // the first image, at the initial time
    AslFrameRecord r;
    r.frame = static_cast<int>(vio_node.step() - 1);
    r.t_ns = input.frame_ns.at(id).at(static_cast<std::size_t>(r.frame));
    r.estimate = pose_of(vio_node.state().imu);
    const auto T = datasets::interpolate_pose(seq.ground_truth, r.t_ns);
    if (!T) {
      throw datasets::DatasetError(seq.ground_truth_source, 0,
                                   "no ground truth at the image of t = " + std::to_string(r.t_ns) + " ns");
    }
    const Eigen::Isometry3d T_W_I = *T * T_B_I;
    r.truth.p_G_I = T_W_I.translation();
    r.truth.q_G_I = Eigen::Quaterniond(T_W_I.linear()).normalized();
    const auto e = protocol::imu_estimate(vio_node.state(), vio_node.step());
    r.x = e.x;
    r.P = e.P;
    r.result = *vio_node.last_frame();
    out.robots[id].push_back(r);
    if (on_frame) on_frame(id, out.robots[id].back());
  });
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

AslEvaluation evaluate_asl(const std::vector<AslFrameRecord>& records, const std::vector<double>& rpe_lengths_m,
                           const std::vector<double>& rpe_durations_s) {
  if (records.empty()) throw std::invalid_argument("evaluate_asl: no processed images");
  AslEvaluation ev;
  ev.frames = static_cast<int>(records.size());
  std::vector<eval::Pose3> truth, est;
  std::vector<double> t;
  double sp = 0, so = 0, no = 0, np = 0, used = 0, ms = 0;
  for (const auto& r : records) {
    truth.push_back(r.truth);
    est.push_back(r.estimate);
    t.push_back(static_cast<double>(r.t_ns - records.front().t_ns) * 1e-9);
    // The filter's errors (no alignment): e_theta = -Log(R_I_G_true R_I_G_est^T) in the IMU frame (quat.hpp), as
    // the covariance's dtheta; e_p = p_true - p_est.
    const vio::JplQuat q_true = vio::rot_to_jpl(r.truth.q_G_I.toRotationMatrix().transpose());
    const vio::JplQuat q_est = vio::rot_to_jpl(r.estimate.q_G_I.toRotationMatrix().transpose());
    const Eigen::Vector3d e_th = vio::jpl_error(q_true, q_est);
    const Eigen::Vector3d e_p = r.truth.p_G_I - r.estimate.p_G_I;
    sp += e_p.squaredNorm();
    so += e_th.squaredNorm() * kDeg * kDeg;
    ev.max_position_m = std::max(ev.max_position_m, e_p.norm());
    ev.final_position_m = e_p.norm();
    ev.final_orientation_deg = e_th.norm() * kDeg;
    // x = [Log(R_G_I) p ...]: the covariance's first block is of the filter's dtheta (imu_estimate copies P).
    no += eval::nees(e_th, r.P.block<3, 3>(0, 0));
    np += eval::nees(e_p, r.P.block<3, 3>(3, 3));
    used += r.result.msckf.features_used;
    ev.zupt_frames += r.result.zupt ? 1 : 0;
    ev.features_rejected_per_frame += r.result.msckf.rejected_chi2 + r.result.msckf.rejected_triangulation;
    ms += r.result.t_propagation_ms + r.result.t_update_ms + r.result.t_marginalization_ms;
  }
  const double n = static_cast<double>(records.size());
  ev.rmse_position_m = std::sqrt(sp / n);
  ev.rmse_orientation_deg = std::sqrt(so / n);
  ev.anees_ori = no / n;
  ev.anees_pos = np / n;
  ev.features_used_per_frame = used / n;
  ev.features_rejected_per_frame /= n;
  ev.ms_per_frame = ms / n;
  ev.duration_s = t.back();
  for (std::size_t i = 1; i < truth.size(); ++i) ev.path_length_m += (truth[i].p_G_I - truth[i - 1].p_G_I).norm();
  ev.ate = eval::absolute_trajectory_error(truth, est);
  for (double d : rpe_lengths_m) ev.rpe_distance.push_back(eval::relative_pose_error(truth, est, d));
  for (double d : rpe_durations_s) ev.rpe_time.push_back(eval::relative_pose_error_time(truth, est, t, d));
  return ev;
}

}  // namespace coopnav::asl
