#include "coopnav/vio/feature.hpp"

#include <algorithm>
#include <cmath>

#include "coopnav/vio/camera_model.hpp"
#include "coopnav/vio/updater_msckf.hpp"

namespace coopnav::vio {

void FeatureDatabase::add(const CameraFrame& frame) {
  for (const auto& o : frame.observations) {
    auto& tr = tracks_[o.id];
    tr.id = o.id;
    tr.obs.push_back(TrackObservation{frame.t_cam, frame.cam, o.uv});
  }
}

std::vector<FeatureTrack> FeatureDatabase::take_lost(double t_cam) {
  std::vector<FeatureTrack> out;
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    if (it->second.obs.empty() || it->second.obs.back().t_cam < t_cam - 1e-7) {
      out.push_back(std::move(it->second));
      it = tracks_.erase(it);
    } else {
      ++it;
    }
  }
  return out;
}

std::vector<FeatureTrack> FeatureDatabase::take_observed_at(double t_cam) {
  std::vector<FeatureTrack> out;
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    bool seen = false;
    for (const auto& o : it->second.obs) seen = seen || std::abs(o.t_cam - t_cam) < 1e-7;
    if (seen) {
      out.push_back(std::move(it->second));
      it = tracks_.erase(it);
    } else {
      ++it;
    }
  }
  return out;
}

void FeatureDatabase::drop_older_than(double t_cam) {
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    auto& obs = it->second.obs;
    std::vector<TrackObservation> kept;
    for (const auto& o : obs)
      if (o.t_cam >= t_cam - 1e-7) kept.push_back(o);
    obs = std::move(kept);
    if (obs.empty()) it = tracks_.erase(it);
    else ++it;
  }
}

namespace {
struct CamPose {
  Eigen::Matrix3d R_C_G;
  Eigen::Vector3d p_G_C;
  Eigen::Vector2d uv;  // undistorted normalized coordinates
};

/// The camera poses (current clone estimates) and undistorted observations of `track` that have a clone in `state`.
void add_views(const State& state, const FeatureTrack& track, std::vector<CamPose>& views) {
  for (const auto& o : track.obs) {
    const int k = state.find_clone(o.t_cam);
    if (k < 0) continue;
    const auto& cal = state.cams[o.cam];
    const Eigen::Matrix3d R_C_I = jpl_to_rot(cal.q_C_I);
    const Eigen::Matrix3d R_I_G = jpl_to_rot(state.clones[k].q_I_G);
    CamPose v;
    v.R_C_G = R_C_I * R_I_G;
    v.p_G_C = state.clones[k].p_G_I - v.R_C_G.transpose() * cal.p_C_I;
    v.uv = undistort(cal.model, cal.zeta, o.uv);
    views.push_back(v);
  }
}

std::optional<Eigen::Vector3d> triangulate_views(const std::vector<CamPose>& views, const TriangulationOptions& options) {
  if (views.size() < 2) return std::nullopt;
  // Linear solution.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> bearings;
  for (const auto& v : views) {
    const Eigen::Vector3d d = (v.R_C_G.transpose() * Eigen::Vector3d(v.uv(0), v.uv(1), 1.0)).normalized();
    bearings.push_back(d);
    const Eigen::Matrix3d N = Eigen::Matrix3d::Identity() - d * d.transpose();
    A += N;
    b += N * v.p_G_C;
  }
  if (options.min_parallax_deg > 0.0) {
    double min_cos = 1.0;
    for (const auto& d : bearings) min_cos = std::min(min_cos, d.dot(bearings.front()));
    for (const auto& d : bearings) min_cos = std::min(min_cos, d.dot(bearings.back()));
    if (min_cos > std::cos(options.min_parallax_deg * M_PI / 180.0)) return std::nullopt;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(A);
  const double ev_min = es.eigenvalues()(0), ev_max = es.eigenvalues()(2);
  if (ev_min <= 0.0 || ev_max / ev_min > options.max_condition) return std::nullopt;
  Eigen::Vector3d p = A.ldlt().solve(b);
  // Gauss-Newton (Levenberg-damped) on the normalized reprojection error.
  double lambda = 1e-3;
  auto cost = [&](const Eigen::Vector3d& pf) {
    double c = 0.0;
    for (const auto& v : views) {
      const Eigen::Vector3d pc = v.R_C_G * (pf - v.p_G_C);
      if (pc.z() <= 1e-6) return 1e30;
      c += (v.uv - pc.head<2>() / pc.z()).squaredNorm();
    }
    return c;
  };
  double c0 = cost(p);
  for (int it = 0; it < options.gauss_newton_iterations; ++it) {
    Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero();
    Eigen::Vector3d Jte = Eigen::Vector3d::Zero();
    for (const auto& v : views) {
      const Eigen::Vector3d pc = v.R_C_G * (p - v.p_G_C);
      const double iz = 1.0 / pc.z();
      Eigen::Matrix<double, 2, 3> d_uv_d_pc;
      d_uv_d_pc << iz, 0.0, -pc.x() * iz * iz, 0.0, iz, -pc.y() * iz * iz;
      const Eigen::Matrix<double, 2, 3> J = d_uv_d_pc * v.R_C_G;
      const Eigen::Vector2d e = v.uv - pc.head<2>() * iz;
      JtJ += J.transpose() * J;
      Jte += J.transpose() * e;
    }
    Eigen::Matrix3d Hd = JtJ;
    Hd.diagonal() *= (1.0 + lambda);
    const Eigen::Vector3d dp = Hd.ldlt().solve(Jte);
    const double c1 = cost(p + dp);
    if (c1 < c0) {
      p += dp;
      lambda = std::max(lambda * 0.1, 1e-8);
      const bool converged = (c0 - c1) < 1e-14 || dp.norm() < 1e-8 * (1.0 + p.norm());
      c0 = c1;
      if (converged) break;
    } else {
      lambda *= 10.0;
      if (lambda > 1e6) break;
    }
  }
  for (const auto& v : views) {
    const Eigen::Vector3d pc = v.R_C_G * (p - v.p_G_C);
    if (pc.z() < options.min_depth) return std::nullopt;
  }
  if ((p - views.front().p_G_C).norm() > options.max_distance) return std::nullopt;
  return p;
}

}  // namespace

std::optional<Eigen::Vector3d> triangulate(const State& state, const FeatureTrack& track,
                                           const TriangulationOptions& options) {
  std::vector<CamPose> views;
  add_views(state, track, views);
  return triangulate_views(views, options);
}

std::optional<Eigen::Vector3d> triangulate(const std::vector<RobotTrack>& tracks, const TriangulationOptions& options) {
  std::vector<CamPose> views;
  for (const auto& t : tracks) add_views(*t.state, *t.track, views);
  return triangulate_views(views, options);
}

std::optional<Eigen::Vector3d> zero_parallax_point(const State& state, const FeatureTrack& track,
                                                   const ZeroParallaxOptions& options) {
  if (!options.enabled) return std::nullopt;
  struct View {
    Eigen::Matrix3d R_C_G;
    Eigen::Vector3d p_G_C;
    const TrackObservation* obs;
  };
  std::vector<View> views;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Vector3d ray_a = Eigen::Vector3d::Zero();
  for (const auto& o : track.obs) {
    const int k = state.find_clone(o.t_cam);
    if (k < 0) continue;
    const auto& cal = state.cams[o.cam];
    View v;
    v.R_C_G = jpl_to_rot(cal.q_C_I) * jpl_to_rot(state.clones[k].q_I_G);
    v.p_G_C = state.clones[k].p_G_I - v.R_C_G.transpose() * cal.p_C_I;
    v.obs = &o;
    const Eigen::Vector2d uv = undistort(cal.model, cal.zeta, o.uv);
    const Eigen::Vector3d ray = v.R_C_G.transpose() * Eigen::Vector3d(uv(0), uv(1), 1.0);
    if (views.empty()) ray_a = ray;
    sum += ray.normalized();
    views.push_back(v);
  }
  const int m = static_cast<int>(views.size());
  if (m < 2) return std::nullopt;
  // chi-square test of "one direction d in G explains every observation" in pixels (see ZeroParallaxOptions)
  const Eigen::Vector3d d = sum.normalized();
  double chi2 = 0.0;
  for (const auto& v : views) {
    const Eigen::Vector3d c = v.R_C_G * d;
    if (c.z() <= 1e-6) return std::nullopt;
    const auto& cal = state.cams[v.obs->cam];
    chi2 += (v.obs->uv - distort(cal.model, cal.zeta, c.head<2>() / c.z())).squaredNorm();
  }
  chi2 /= options.pixel_sigma * options.pixel_sigma;
  if (!(chi2 < chi2_threshold(2 * m - 2, options.confidence))) return std::nullopt;
  return Eigen::Vector3d(views.front().p_G_C + options.depth * ray_a);  // depth along the anchor camera's optical axis
}

}  // namespace coopnav::vio
