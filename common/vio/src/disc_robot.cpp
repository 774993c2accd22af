// DiscVioRobot (disc_robot.hpp): one DISC-VIO robot's bookkeeping of an image.
#include "coopnav/vio/disc_robot.hpp"

#include <algorithm>

#include "coopnav/vio/state_helper.hpp"

namespace coopnav::vio {

DiscVioRobot::DiscVioRobot(int id, State initial, std::vector<int> team, const VioOptions& options,
                           const DiscOptions& disc)
    : id_(id),
      state_(std::move(initial)),
      max_clones_(options.max_clones),
      propagator_(options.noise, options.msckf.use_fej),
      updater_(id, std::move(team), disc) {}

void DiscVioRobot::propagate_and_clone(const CameraFrame& f, double t_imu) {
  const Eigen::Vector3d w_hat = propagator_.propagate(state_, t_imu);  // (12)
  augment_clone(state_, f.cam, f.t_cam, w_hat);                        // (15)
  tracks_.add(f);
  for (const auto& ob : f.observations) {
    auto& tr = seen_[ob.id];
    tr.id = ob.id;
    tr.obs.push_back({f.t_cam, f.cam, ob.uv});
  }
}

void DiscVioRobot::hear(int neighbour, const std::vector<std::uint64_t>& ids, double t_cam, double oldest) {
  for (auto id : ids) heard_[id][neighbour].push_back(t_cam);
  neighbour_oldest_[neighbour] = oldest;
}

DiscVioRobot::Ready DiscVioRobot::take_ready(double t_cam, const std::function<Reach(int)>& reach) {
  Ready out;
  std::vector<FeatureTrack> ready = tracks_.take_lost(t_cam);
  if (static_cast<int>(state_.clones.size()) > max_clones_) {
    for (auto& tr : tracks_.take_observed_at(state_.clones.front().t_cam)) ready.push_back(std::move(tr));
  }
  for (auto& tr : ready) {
    const auto h = heard_.find(tr.id);
    if (h == heard_.end()) {
      out.independent.push_back(std::move(tr));
      continue;
    }
    for (const auto& [j, stamps] : h->second) {  // N_f without i
      switch (reach(j)) {
        case Reach::kAbsent: ++out.skipped_absent; break;
        case Reach::kOutOfRange: ++out.skipped_out_of_range; break;
        case Reach::kYes: out.requests[j].push_back({tr.id, stamps}); break;
      }
    }
    heard_.erase(h);  // the neighbours' observations of it so far are used now, never again by robot i
    out.common.push_back(std::move(tr));
  }
  return out;
}

DiscStats DiscVioRobot::update(const std::vector<FeatureTrack>& independent, const std::vector<FeatureTrack>& common,
                               const std::vector<NeighbourReply>& replies) {
  return updater_.update(state_, independent, common, replies);
}

void DiscVioRobot::finish_image() {
  while (static_cast<int>(state_.clones.size()) > max_clones_) marginalize_oldest_clone(state_);
  const double oldest = state_.clones.front().t_cam;
  tracks_.drop_older_than(oldest);
  for (auto it = seen_.begin(); it != seen_.end();) {  // no clone left for these observations
    auto& obs = it->second.obs;
    obs.erase(std::remove_if(obs.begin(), obs.end(), [&](const TrackObservation& o) { return o.t_cam < oldest - 1e-7; }),
              obs.end());
    it = obs.empty() ? seen_.erase(it) : std::next(it);
  }
  for (auto f = heard_.begin(); f != heard_.end();) {  // neighbours' observations older than their oldest clone
    for (auto n = f->second.begin(); n != f->second.end();) {
      const auto o = neighbour_oldest_.find(n->first);
      if (o != neighbour_oldest_.end()) {
        auto& t = n->second;
        t.erase(std::remove_if(t.begin(), t.end(), [&](double s) { return s < o->second - 1e-7; }), t.end());
      }
      n = n->second.empty() ? f->second.erase(n) : std::next(n);
    }
    f = f->second.empty() ? heard_.erase(f) : std::next(f);
  }
}

FrameResult disc_frame_result(const DiscStats& ds, double ms_propagation, double ms_update, double ms_marginalization) {
  FrameResult fr;
  fr.msckf = ds.independent;
  fr.msckf.features_in += ds.common_in;
  fr.msckf.features_used += ds.common_used;
  fr.msckf.rejected_chi2 += ds.common_rejected_chi2;
  fr.msckf.rejected_triangulation += ds.common_rejected_triangulation;
  fr.msckf.rows = ds.ekf_rows + ds.ci_rows;
  fr.t_propagation_ms = ms_propagation;
  fr.t_update_ms = ms_update;
  fr.t_marginalization_ms = ms_marginalization;
  return fr;
}

void add_disc_stats(DiscStats& a, const DiscStats& b) {
  a.independent.features_in += b.independent.features_in;
  a.independent.features_used += b.independent.features_used;
  a.independent.rejected_triangulation += b.independent.rejected_triangulation;
  a.independent.zero_parallax += b.independent.zero_parallax;
  a.independent.rejected_chi2 += b.independent.rejected_chi2;
  a.independent.rows += b.independent.rows;
  a.common_in += b.common_in;
  a.common_used += b.common_used;
  a.common_rejected_triangulation += b.common_rejected_triangulation;
  a.common_rejected_chi2 += b.common_rejected_chi2;
  a.common_no_rows += b.common_no_rows;
  a.common_failed += b.common_failed;
  a.bottom_used += b.bottom_used;
  a.bottom_rejected_chi2 += b.bottom_rejected_chi2;
  a.ekf_rows += b.ekf_rows;
  a.ci_rows += b.ci_rows;
  a.ci_updates += b.ci_updates;
  a.neighbour_terms += b.neighbour_terms;
  a.omega_i_sum += b.omega_i_sum;
  a.reply_bytes += b.reply_bytes;
  a.replies += b.replies;
  a.ms_independent += b.ms_independent;
  a.ms_common += b.ms_common;
  a.ms_ekf += b.ms_ekf;
  a.ms_ci += b.ms_ci;
}

}  // namespace coopnav::vio
