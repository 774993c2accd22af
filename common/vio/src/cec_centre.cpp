#include "coopnav/vio/cec_centre.hpp"

#include <algorithm>

namespace coopnav::vio {

void CecFeatureCentre::add(int robot, const CameraFrame& frame) {
  for (const auto& o : frame.observations) {
    auto& tr = features_[o.id][robot];
    tr.id = o.id;
    tr.obs.push_back({frame.t_cam, frame.cam, o.uv});
  }
}

std::vector<TeamFeature> CecFeatureCentre::take_ready(const std::map<int, RobotWindow>& windows) {
  std::vector<TeamFeature> out;
  for (auto it = features_.begin(); it != features_.end();) {
    const auto& tracks = it->second;
    bool all_lost = true, any_lost = false, any_long = false, any_oldest = false;
    for (const auto& [robot, tr] : tracks) {
      const auto w = windows.find(robot);
      const bool lost = w != windows.end() && tr.obs.back().t_cam < w->second.latest_t_cam;
      all_lost = all_lost && lost;
      any_lost = any_lost || lost;
      any_long = any_long || static_cast<int>(tr.obs.size()) >= max_track_length_;
      if (w != windows.end() && w->second.full) {
        any_oldest = any_oldest || std::any_of(tr.obs.begin(), tr.obs.end(), [&](const TrackObservation& o) {
                       return o.t_cam == w->second.oldest_t_cam;
                     });
      }
    }
    const bool ready = tracks.size() == 1 ? (any_lost || any_oldest) : (all_lost || any_long || any_oldest);
    if (!ready) {
      ++it;
      continue;
    }
    TeamFeature f;
    f.id = it->first;
    for (const auto& [robot, tr] : tracks) f.tracks.emplace_back(robot, tr);
    out.push_back(std::move(f));
    it = features_.erase(it);
  }
  return out;
}

void CecFeatureCentre::drop_older_than(int robot, double t_cam) {
  for (auto it = features_.begin(); it != features_.end();) {
    auto r = it->second.find(robot);
    if (r != it->second.end()) {
      auto& obs = r->second.obs;
      obs.erase(std::remove_if(obs.begin(), obs.end(), [&](const TrackObservation& o) { return o.t_cam < t_cam; }),
                obs.end());
      if (obs.empty()) it->second.erase(r);
    }
    if (it->second.empty()) it = features_.erase(it);
    else ++it;
  }
}

}  // namespace coopnav::vio
