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
/// A camera's calibration values as t_offset(1), q_C_I(4), p_C_I(3), intrinsics(8), appended; and back from 16 values.
void put_calib(const vio::CameraCalib& c, std::vector<double>& out) {
  out.push_back(c.t_offset);
  out.insert(out.end(), c.q_C_I.data(), c.q_C_I.data() + 4);
  out.insert(out.end(), c.p_C_I.data(), c.p_C_I.data() + 3);
  out.insert(out.end(), c.zeta.data(), c.zeta.data() + 8);
}
void get_calib(const double* v, vio::CameraCalib& c) {
  c.t_offset = v[0];
  c.q_C_I = Eigen::Map<const Eigen::Vector4d>(v + 1);
  c.p_C_I = Eigen::Map<const Eigen::Vector3d>(v + 5);
  c.zeta = Eigen::Map<const vio::Intrinsics>(v + 8);
}
/// A clone's pose and first estimate, appended as q(4) p(3) to each list.
void put_clone(const vio::Clone& c, std::vector<double>& stamps, std::vector<double>& poses, std::vector<double>& fej) {
  stamps.push_back(c.t_cam);
  poses.insert(poses.end(), c.q_I_G.data(), c.q_I_G.data() + 4);
  poses.insert(poses.end(), c.p_G_I.data(), c.p_G_I.data() + 3);
  fej.insert(fej.end(), c.q_I_G_fej.data(), c.q_I_G_fej.data() + 4);
  fej.insert(fej.end(), c.p_G_I_fej.data(), c.p_G_I_fej.data() + 3);
}
/// Clone k of the lists (sizes checked by the caller).
vio::Clone get_clone(const std::vector<double>& stamps, const std::vector<double>& poses, const std::vector<double>& fej,
                     std::size_t k) {
  vio::Clone c;
  c.t_cam = stamps[k];
  const double* p = poses.data() + kPoseValues * k;
  const double* f = fej.data() + kPoseValues * k;
  c.q_I_G = Eigen::Map<const Eigen::Vector4d>(p);
  c.p_G_I = Eigen::Map<const Eigen::Vector3d>(p + 4);
  c.q_I_G_fej = Eigen::Map<const Eigen::Vector4d>(f);
  c.p_G_I_fej = Eigen::Map<const Eigen::Vector3d>(f + 4);
  return c;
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
    put_calib(c, w.calibration());
  }
  for (const auto& c : s.clones) put_clone(c, w.clone_stamps(), w.clone_poses(), w.clone_poses_fej());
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
    get_calib(w.calibration().data() + kCalibValues * c, s.cams[c]);
  }
  for (std::size_t k = 0; k < clones; ++k) s.clones.push_back(get_clone(w.clone_stamps(), w.clone_poses(), w.clone_poses_fej(), k));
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

msg::FeatureFrame to_msg(const vio::CameraFrame& image) {
  msg::FeatureFrame f;
  f.stamp(image.t_cam);
  for (const auto& o : image.observations) {
    msg::FeatureObservation m;
    m.feature_id(o.id);
    m.camera(static_cast<uint32_t>(image.cam));
    m.u(o.uv.x());
    m.v(o.uv.y());
    f.features().push_back(std::move(m));
  }
  return f;
}

msg::NeighbourReply to_msg(const vio::NeighbourReply& r) {
  msg::NeighbourReply m;
  for (std::size_t c = 0; c < r.cams.size(); ++c) {
    const auto& cam = r.cams[c];
    msg::ReplyCamera mc;
    put_calib(cam, mc.calibration());
    mc.model(cam.model == vio::DistortionModel::kEquidistant ? 1 : 0);
    mc.width(static_cast<uint32_t>(cam.width));
    mc.height(static_cast<uint32_t>(cam.height));
    if (c < r.cam_options.size()) {
      mc.estimate_time_offset(r.cam_options[c].estimate_time_offset);
      mc.estimate_extrinsics(r.cam_options[c].estimate_extrinsics);
      mc.estimate_intrinsics(r.cam_options[c].estimate_intrinsics);
    }
    m.cameras().push_back(std::move(mc));
  }
  for (const auto& c : r.clones) put_clone(c, m.clone_stamps(), m.clone_poses(), m.clone_poses_fej());
  for (const auto& t : r.tracks) {
    msg::ReplyTrack mt;
    mt.feature_id(t.id);
    for (const auto& o : t.obs) {
      mt.stamps().push_back(o.t_cam);
      mt.cameras().push_back(static_cast<uint32_t>(o.cam));
      mt.uv().push_back(o.uv.x());
      mt.uv().push_back(o.uv.y());
    }
    m.tracks().push_back(std::move(mt));
  }
  m.P(protocol::to_msg(r.P));
  return m;
}

vio::NeighbourReply reply_from_msg(const msg::NeighbourReply& m) {
  const auto need = [](bool ok, const std::string& what) {
    if (!ok) throw std::invalid_argument("neighbour reply: " + what);
  };
  vio::NeighbourReply r;
  r.robot = static_cast<int>(m.sender());
  for (std::size_t c = 0; c < m.cameras().size(); ++c) {
    const auto& mc = m.cameras()[c];
    need(mc.calibration().size() == kCalibValues && finite(mc.calibration()),
         "camera " + std::to_string(c) + ": calibration is not 16 finite values");
    need(mc.model() <= 1, "camera " + std::to_string(c) + ": unknown distortion model " + std::to_string(mc.model()));
    vio::CameraCalib cam;
    get_calib(mc.calibration().data(), cam);
    cam.model = mc.model() == 1 ? vio::DistortionModel::kEquidistant : vio::DistortionModel::kRadTan;
    cam.width = static_cast<int>(mc.width());
    cam.height = static_cast<int>(mc.height());
    r.cams.push_back(cam);
    r.cam_options.push_back({mc.estimate_time_offset(), mc.estimate_extrinsics(), mc.estimate_intrinsics()});
  }
  const std::size_t clones = m.clone_stamps().size();
  need(m.clone_poses().size() == kPoseValues * clones && m.clone_poses_fej().size() == kPoseValues * clones,
       "clone poses are not 7 values per clone stamp");
  need(finite(m.clone_stamps()) && finite(m.clone_poses()) && finite(m.clone_poses_fej()), "a clone value is not finite");
  for (std::size_t k = 0; k < clones; ++k) r.clones.push_back(get_clone(m.clone_stamps(), m.clone_poses(), m.clone_poses_fej(), k));
  for (const auto& mt : m.tracks()) {
    const std::size_t n = mt.stamps().size();
    need(mt.cameras().size() == n && mt.uv().size() == 2 * n,
         "track of feature " + std::to_string(mt.feature_id()) + ": stamps, cameras and uv differ in length");
    need(finite(mt.stamps()) && finite(mt.uv()), "track of feature " + std::to_string(mt.feature_id()) + " is not finite");
    vio::FeatureTrack t;
    t.id = mt.feature_id();
    for (std::size_t k = 0; k < n; ++k) {
      t.obs.push_back({mt.stamps()[k], static_cast<int>(mt.cameras()[k]), Eigen::Vector2d(mt.uv()[2 * k], mt.uv()[2 * k + 1])});
    }
    r.tracks.push_back(std::move(t));
  }
  need(well_formed(m.P()) && finite(m.P().data()), "P is not a finite rows x cols matrix");
  r.P = to_eigen(m.P());
  return r;
}

msg::FeatureRequest to_msg(const std::map<int, std::vector<vio::FeatureRequest>>& asks) {
  msg::FeatureRequest m;
  for (const auto& [target, list] : asks) {
    for (const auto& a : list) {
      msg::FeatureAsk ma;
      ma.target(static_cast<uint32_t>(target));
      ma.feature_id(a.feature);
      ma.stamps(a.stamps);
      m.asks().push_back(std::move(ma));
    }
  }
  return m;
}

std::map<int, std::vector<vio::FeatureRequest>> requests_from_msg(const msg::FeatureRequest& m) {
  std::map<int, std::vector<vio::FeatureRequest>> out;
  for (const auto& a : m.asks()) {
    if (!finite(a.stamps())) throw std::invalid_argument("feature request: stamps of feature " + std::to_string(a.feature_id()) + " are not finite");
    out[static_cast<int>(a.target())].push_back({a.feature_id(), a.stamps()});
  }
  return out;
}

}  // namespace coopnav::protocol
