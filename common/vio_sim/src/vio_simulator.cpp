#include "coopnav/vio_sim/vio_simulator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "coopnav/models/random.hpp"
#include "coopnav/vio/camera_model.hpp"
#include "coopnav/vio/quat.hpp"

namespace coopnav::vio_sim {

using namespace coopnav::vio;
using models::Rng;

namespace streams {
constexpr std::uint64_t kImuNoise = 101, kPixelNoise = 102, kMap = 103, kInit = 104;
}

CameraCalib VioSimConfig::default_camera() {
  CameraCalib c;  // intrinsics default to EuRoC cam0 (state.hpp)
  Eigen::Matrix3d R_I_C;
  R_I_C << 0.0148655429818, -0.999880929698, 0.00414029679422,  //
      0.999557249008, 0.0149672133247, 0.025715529948,         //
      -0.0257744366974, 0.00375618835797, 0.999660727178;
  const Eigen::Vector3d p_I_C(-0.0216401454975, -0.064676986768, 0.00981073058949);  // camera in IMU frame
  const Eigen::Quaterniond q(R_I_C);  // re-orthonormalize
  const Eigen::Matrix3d R_C_I = q.normalized().toRotationMatrix().transpose();
  c.q_C_I = rot_to_jpl(R_C_I);
  c.p_C_I = -R_C_I * p_I_C;
  c.t_offset = 0.0;
  return c;
}

namespace {

// Visible pixel of map point p (true calibration), or false.
template <class Pose>
bool visible(const Pose& pose, const CameraCalib& cam, const Eigen::Vector3d& p, double max_range,
             Eigen::Vector2d& pixel) {
  const Eigen::Vector3d p_I = jpl_to_rot(pose.q_I_G) * (p - pose.p_G_I);
  const Eigen::Vector3d p_C = jpl_to_rot(cam.q_C_I) * p_I + cam.p_C_I;
  if (p_C.z() < 0.2 || p_C.norm() > max_range) return false;
  const Eigen::Vector2d uv = p_C.head<2>() / p_C.z();
  if (uv.norm() > 1.2) return false;  // keep away from the fold of the distortion polynomial
  pixel = distort(cam.model, cam.zeta, uv);
  return pixel.x() >= 0.0 && pixel.y() >= 0.0 && pixel.x() < cam.width && pixel.y() < cam.height;
}

std::vector<TumPose> moved(std::vector<TumPose> poses, double yaw, const Eigen::Vector3d& offset) {
  if (yaw == 0.0 && offset.isZero()) return poses;
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Quaterniond qz(Rz);
  for (auto& p : poses) {
    p.p_G_I = Rz * p.p_G_I + offset;
    p.q_G_I = (qz * p.q_G_I).normalized();
  }
  return poses;
}

}  // namespace

VioSimulator::VioSimulator(const VioSimConfig& config) : VioSimulator(config, Deferred{}) {
  Rng rng_map(config_.map_seed, static_cast<std::uint64_t>(config_.robot_id), streams::kMap);
  extend_map(map_, rng_map);
  observe(map_);
}

std::vector<VioSimulator> VioSimulator::team(const std::vector<VioSimConfig>& configs) {
  std::vector<VioSimulator> sims;
  for (const auto& c : configs) sims.push_back(VioSimulator(c, Deferred{}));
  std::vector<Eigen::Vector3d> map;
  if (!configs.empty()) {
    Rng rng_map(configs.front().map_seed, 0, streams::kMap);
    for (const auto& s : sims) s.extend_map(map, rng_map);
  }
  for (auto& s : sims) s.observe(map);
  return sims;
}

VioSimulator::VioSimulator(const VioSimConfig& config, Deferred)
    : config_(config),
      spline_(moved(read_tum(config.trajectory_path), config.world_yaw, config.world_offset), config.knot_dt) {
  const std::uint64_t robot = static_cast<std::uint64_t>(config_.robot_id);
  t_start_ = spline_.t_min() + config_.start_offset;
  // Skip the beginning until the platform has travelled start_distance (handheld / resting starts give no parallax).
  for (double dist = 0.0; dist < config_.start_distance && t_start_ < spline_.t_max() - 1.0; t_start_ += 0.01)
    dist += (spline_.evaluate(t_start_ + 0.01).p_G_I - spline_.evaluate(t_start_).p_G_I).norm();
  t_end_ = spline_.t_max() - 0.2;
  if (config_.duration > 0.0) t_end_ = std::min(t_end_, t_start_ + config_.duration);
  if (t_end_ <= t_start_ + 1.0) throw std::runtime_error("VioSimulator: time range too short");
  const Eigen::Vector3d g(0.0, 0.0, config_.noise.gravity);

  // IMU (5)-(6).
  Rng rng_imu(config_.seed, robot, streams::kImuNoise);
  const double dt = 1.0 / config_.imu_rate;
  Eigen::Vector3d bg = config_.b_g0, ba = config_.b_a0;
  const double sg = config_.noise.sigma_g / std::sqrt(dt), sa = config_.noise.sigma_a / std::sqrt(dt);
  const double swg = config_.noise.sigma_wg * std::sqrt(dt), swa = config_.noise.sigma_wa * std::sqrt(dt);
  for (long i = 0;; ++i) {
    const double t = t_start_ + static_cast<double>(i) * dt;
    if (t > t_end_) break;
    const SplineSample s = spline_.evaluate(t);
    ImuSample m;
    m.t = t;
    Eigen::Vector3d ng, na;
    for (int k = 0; k < 3; ++k) ng(k) = rng_imu.normal();
    for (int k = 0; k < 3; ++k) na(k) = rng_imu.normal();
    m.w_m = s.w_I + bg + sg * ng;
    m.a_m = s.R_G_I.transpose() * (s.a_G_I + g) + ba + sa * na;
    imu_.push_back(m);
    bg_.push_back(bg);
    ba_.push_back(ba);
    Eigen::Vector3d wg, wa;
    for (int k = 0; k < 3; ++k) wg(k) = rng_imu.normal();
    for (int k = 0; k < 3; ++k) wa(k) = rng_imu.normal();
    bg += swg * wg;
    ba += swa * wa;
  }

  // Camera frame times (camera clock) and true capture poses.
  const CameraCalib& cam = config_.camera;
  for (long k = 1;; ++k) {
    const double tc = t_start_ + static_cast<double>(k) / config_.cam_rate;
    if (tc + cam.t_offset > t_end_ - 0.05) break;
    const SplineSample s = spline_.evaluate(tc + cam.t_offset);
    t_cams_.push_back(tc);
    poses_.push_back(FramePose{rot_to_jpl(s.R_G_I.transpose()), s.p_G_I});
  }
}

void VioSimulator::extend_map(std::vector<Eigen::Vector3d>& map, Rng& rng_map) const {
  const CameraCalib& cam = config_.camera;
  const double max_range = 2.0 * config_.max_depth;
  const int N = config_.features_per_frame;
  for (const auto& pose : poses_) {
    int count = 0;
    Eigen::Vector2d px;
    for (const auto& p : map) count += visible(pose, cam, p, max_range, px) ? 1 : 0;
    const Eigen::Matrix3d R_C_G = jpl_to_rot(cam.q_C_I) * jpl_to_rot(pose.q_I_G);
    const Eigen::Vector3d p_G_C = pose.p_G_I - R_C_G.transpose() * cam.p_C_I;
    int guard = 0;
    while (count < N && guard++ < 100 * N) {
      const Eigen::Vector2d pix(rng_map.uniform(0.0, cam.width), rng_map.uniform(0.0, cam.height));
      const double depth = rng_map.uniform(config_.min_depth, config_.max_depth);
      const Eigen::Vector2d uv = undistort(cam.model, cam.zeta, pix);
      const Eigen::Vector3d p = p_G_C + R_C_G.transpose() * (Eigen::Vector3d(uv.x(), uv.y(), 1.0) * depth);
      if (!visible(pose, cam, p, max_range, px)) continue;
      map.push_back(p);
      ++count;
    }
  }
}

void VioSimulator::observe(const std::vector<Eigen::Vector3d>& map) {
  if (&map != &map_) map_ = map;
  // Pass 2: observations (lowest ids first, so tracks persist), pixel noise.
  const CameraCalib& cam = config_.camera;
  const double max_range = 2.0 * config_.max_depth;
  const int N = config_.features_per_frame;
  Rng rng_px(config_.seed, static_cast<std::uint64_t>(config_.robot_id), streams::kPixelNoise);
  for (std::size_t k = 0; k < poses_.size(); ++k) {
    CameraFrame f;
    f.t_cam = t_cams_[k];
    f.cam = 0;
    Eigen::Vector2d px;
    for (std::size_t id = 0; id < map_.size() && static_cast<int>(f.observations.size()) < N; ++id) {
      if (!visible(poses_[k], cam, map_[id], max_range, px)) continue;
      const double nx = rng_px.normal(), ny = rng_px.normal();
      f.observations.push_back(FeatureObservation{id, px + config_.pixel_sigma * Eigen::Vector2d(nx, ny)});
    }
    frames_.push_back(std::move(f));
  }
}

TruthState VioSimulator::truth(double t) const {
  const SplineSample s = spline_.evaluate(t);
  TruthState x;
  x.t = t;
  x.imu.q_I_G = rot_to_jpl(s.R_G_I.transpose());
  x.imu.p_G_I = s.p_G_I;
  x.imu.v_G_I = s.v_G_I;
  const double dt = 1.0 / config_.imu_rate;
  const double f = std::clamp((t - t_start_) / dt, 0.0, static_cast<double>(imu_.size() - 1));
  const std::size_t i = std::min(static_cast<std::size_t>(f), imu_.size() - 2);
  const double a = f - static_cast<double>(i);
  x.imu.b_g = (1.0 - a) * bg_[i] + a * bg_[i + 1];
  x.imu.b_a = (1.0 - a) * ba_[i] + a * ba_[i + 1];
  return x;
}

State make_initial_state(const VioSimulator& sim, double t, const std::vector<CameraOptions>& options,
                         const InitialSigmas& s, std::uint64_t seed, double scale) {
  const TruthState tr = sim.truth(t);
  std::vector<CameraCalib> cams(options.size(), sim.config().camera);
  State st(t, tr.imu, cams, options);
  Eigen::VectorXd sig(st.size());
  sig.segment<3>(State::kTheta).setConstant(s.theta);
  sig.segment<3>(State::kPos).setConstant(s.pos);
  sig.segment<3>(State::kVel).setConstant(s.vel);
  sig.segment<3>(State::kBg).setConstant(s.bg);
  sig.segment<3>(State::kBa).setConstant(s.ba);
  for (int c = 0; c < st.num_cams(); ++c) {
    if (st.time_offset_index(c) >= 0) sig(st.time_offset_index(c)) = s.t_offset;
    if (st.extrinsics_index(c) >= 0) {
      sig.segment<3>(st.extrinsics_index(c)).setConstant(s.ext_theta);
      sig.segment<3>(st.extrinsics_index(c) + 3).setConstant(s.ext_pos);
    }
    if (st.intrinsics_index(c) >= 0) {
      const int i = st.intrinsics_index(c);
      sig.segment<2>(i).setConstant(s.focal);
      sig.segment<2>(i + 2).setConstant(s.center);
      sig.segment<4>(i + 4).setConstant(s.dist);
    }
  }
  st.P = sig.array().square().matrix().asDiagonal();
  Rng rng(seed, static_cast<std::uint64_t>(sim.config().robot_id), streams::kInit);
  Eigen::VectorXd dx(st.size());
  for (int i = 0; i < st.size(); ++i) dx(i) = scale * sig(i) * rng.normal();
  st.boxplus(dx);
  st.imu_fej = st.imu;
  return st;
}

Eigen::Vector3d orientation_error(const ImuState& truth, const ImuState& est) {
  return jpl_error(truth.q_I_G, est.q_I_G);
}

void VioSimulator::replace_frames(std::vector<vio::CameraFrame> frames) {
  if (frames.size() != frames_.size())
    throw std::invalid_argument("VioSimulator::replace_frames: " + std::to_string(frames.size()) + " frames for " +
                                std::to_string(frames_.size()));
  for (std::size_t k = 0; k < frames.size(); ++k) {
    if (frames[k].t_cam != frames_[k].t_cam || frames[k].cam != frames_[k].cam)
      throw std::invalid_argument("VioSimulator::replace_frames: frame " + std::to_string(k) +
                                  " has another time or camera than the simulated one");
  }
  frames_ = std::move(frames);
}

}  // namespace coopnav::vio_sim
