#include "coopnav/protocol/vio_convert.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "coopnav/protocol/convert.hpp"

namespace coopnav::protocol {

namespace {

constexpr std::size_t kImuValues = 16, kPoseValues = 7, kCalibValues = 16;

void put_imu(const vio::ImuState& s, std::vector<double>& out) {
  out.clear();
  for (const auto* v : {&s.q_I_G}) out.insert(out.end(), v->data(), v->data() + 4);
  for (const auto* v : {&s.p_G_I, &s.v_G_I, &s.b_g, &s.b_a}) out.insert(out.end(), v->data(), v->data() + 3);
}
vio::ImuState get_imu(const std::vector<double>& in) {
  vio::ImuState s;
  s.q_I_G = Eigen::Map<const Eigen::Vector4d>(in.data());
  s.p_G_I = Eigen::Map<const Eigen::Vector3d>(in.data() + 4);
  s.v_G_I = Eigen::Map<const Eigen::Vector3d>(in.data() + 7);
  s.b_g = Eigen::Map<const Eigen::Vector3d>(in.data() + 10);
  s.b_a = Eigen::Map<const Eigen::Vector3d>(in.data() + 13);
  return s;
}
bool finite(const std::vector<double>& v) {
  for (double x : v) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}
void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("VIO state message: " + what);
}

}  // namespace

msg::CloneWindow to_msg(const vio::State& s) {
  msg::CloneWindow w;
  w.stamp(s.time);
  put_imu(s.imu, w.imu_state());
  put_imu(s.imu_fej, w.imu_state_fej());
  for (const auto& c : s.cams) {
    w.calibration().push_back(c.t_offset);
    w.calibration().insert(w.calibration().end(), c.q_C_I.data(), c.q_C_I.data() + 4);
    w.calibration().insert(w.calibration().end(), c.p_C_I.data(), c.p_C_I.data() + 3);
    w.calibration().insert(w.calibration().end(), c.zeta.data(), c.zeta.data() + 8);
  }
  for (const auto& c : s.clones) {
    w.clone_stamps().push_back(c.t_cam);
    w.clone_poses().insert(w.clone_poses().end(), c.q_I_G.data(), c.q_I_G.data() + 4);
    w.clone_poses().insert(w.clone_poses().end(), c.p_G_I.data(), c.p_G_I.data() + 3);
    w.clone_poses_fej().insert(w.clone_poses_fej().end(), c.q_I_G_fej.data(), c.q_I_G_fej.data() + 4);
    w.clone_poses_fej().insert(w.clone_poses_fej().end(), c.p_G_I_fej.data(), c.p_G_I_fej.data() + 3);
  }
  w.P(protocol::to_msg(s.P));
  return w;
}

vio::State from_msg(const msg::CloneWindow& w, const vio::State& layout) {
  const std::size_t clones = w.clone_stamps().size();
  require(w.imu_state().size() == kImuValues && w.imu_state_fej().size() == kImuValues, "the IMU state is not 16 values");
  require(w.clone_poses().size() == kPoseValues * clones && w.clone_poses_fej().size() == kPoseValues * clones,
          "clone poses are not 7 values per clone stamp");
  require(w.calibration().size() == kCalibValues * layout.cams.size(),
          "calibration has " + std::to_string(w.calibration().size()) + " values for " +
              std::to_string(layout.cams.size()) + " cameras (16 each)");
  require(std::isfinite(w.stamp()) && finite(w.imu_state()) && finite(w.imu_state_fej()) && finite(w.clone_stamps()) &&
              finite(w.clone_poses()) && finite(w.clone_poses_fej()) && finite(w.calibration()) && finite(w.P().data()),
          "a value is not finite");
  for (std::size_t k = 1; k < clones; ++k) require(w.clone_stamps()[k] > w.clone_stamps()[k - 1], "clone stamps do not increase");
  vio::State s = layout;
  s.clones.clear();
  s.time = w.stamp();
  s.imu = get_imu(w.imu_state());
  s.imu_fej = get_imu(w.imu_state_fej());
  for (std::size_t c = 0; c < s.cams.size(); ++c) {
    const double* v = w.calibration().data() + kCalibValues * c;
    s.cams[c].t_offset = v[0];
    s.cams[c].q_C_I = Eigen::Map<const Eigen::Vector4d>(v + 1);
    s.cams[c].p_C_I = Eigen::Map<const Eigen::Vector3d>(v + 5);
    s.cams[c].zeta = Eigen::Map<const vio::Intrinsics>(v + 8);
  }
  for (std::size_t k = 0; k < clones; ++k) {
    vio::Clone c;
    c.t_cam = w.clone_stamps()[k];
    const double* p = w.clone_poses().data() + kPoseValues * k;
    const double* f = w.clone_poses_fej().data() + kPoseValues * k;
    c.q_I_G = Eigen::Map<const Eigen::Vector4d>(p);
    c.p_G_I = Eigen::Map<const Eigen::Vector3d>(p + 4);
    c.q_I_G_fej = Eigen::Map<const Eigen::Vector4d>(f);
    c.p_G_I_fej = Eigen::Map<const Eigen::Vector3d>(f + 4);
    s.clones.push_back(c);
  }
  require(well_formed(w.P()), "P's data is not rows x cols");
  require(w.P().rows() == static_cast<uint32_t>(s.size()) && w.P().cols() == static_cast<uint32_t>(s.size()),
          "P is " + std::to_string(w.P().rows()) + "x" + std::to_string(w.P().cols()) + " for a state of " +
              std::to_string(s.size()) + " (" + std::to_string(clones) + " clones)");
  s.P = to_eigen(w.P());
  return s;
}

void to_msg(const vio::CrossFactors& factors, std::vector<uint32_t>& ids, std::vector<msg::Matrix>& sigma) {
  ids.clear();
  sigma.clear();
  for (const auto& [j, s] : factors.all()) {
    ids.push_back(static_cast<uint32_t>(j));
    sigma.push_back(protocol::to_msg(s));
  }
}

vio::CrossFactors factors_from_msg(const std::vector<uint32_t>& ids, const std::vector<msg::Matrix>& sigma, int rows) {
  require(ids.size() == sigma.size(), "factor_ids and sigma differ in length");
  vio::CrossFactors f(rows);
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const int j = static_cast<int>(ids[k]);
    require(!f.has(j), "robot " + std::to_string(j) + "'s factor is listed twice");
    require(well_formed(sigma[k]) && static_cast<int>(sigma[k].rows()) == rows,
            "the factor of robot " + std::to_string(j) + " has " + std::to_string(sigma[k].rows()) + " rows for a state of " +
                std::to_string(rows));
    require(finite(sigma[k].data()), "the factor of robot " + std::to_string(j) + " is not finite");
    f.set(j, to_eigen(sigma[k]));
  }
  return f;
}

}  // namespace coopnav::protocol
