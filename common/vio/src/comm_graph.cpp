// CommLinks (comm_graph.hpp): DISC-VIO's communication neighbours, Zhu et al. Sec. IV-B.
#include "coopnav/vio/comm_graph.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace coopnav::vio {

CommGraph comm_graph_from_string(const std::string& name) {
  if (name == "all") return CommGraph::kAllToAll;
  if (name == "ring") return CommGraph::kRing;
  if (name == "range") return CommGraph::kRange;
  if (name == "none") return CommGraph::kNone;
  throw std::invalid_argument("graph: expected 'all', 'ring', 'range' or 'none', got '" + name + "'");
}

std::string to_string(CommGraph graph) {
  switch (graph) {
    case CommGraph::kAllToAll: return "all";
    case CommGraph::kRing: return "ring";
    case CommGraph::kRange: return "range";
    case CommGraph::kNone: return "none";
  }
  return "?";
}

void validate(const CommGraphOptions& o) {
  if (o.graph == CommGraph::kRange && !(std::isfinite(o.range_m) && o.range_m > 0.0))
    throw std::invalid_argument("range_m: the radius of graph 'range' must be a finite number of metres > 0, got " +
                                std::to_string(o.range_m));
}

CommLinks::CommLinks(CommGraphOptions options, std::vector<int> team, std::map<int, std::vector<Eigen::Vector3d>> positions)
    : options_(options), team_(std::move(team)) {
  validate(options_);
  std::sort(team_.begin(), team_.end());
  if (options_.graph == CommGraph::kRange) {
    for (int id : team_) {
      auto it = positions.find(id);
      if (it == positions.end())
        throw std::invalid_argument("graph 'range': no true positions of robot " + std::to_string(id));
      positions_[id] = std::move(it->second);
    }
  }
}

bool CommLinks::linked(long step, int a, int b) const {
  const auto in_team = [&](int id) { return std::binary_search(team_.begin(), team_.end(), id); };
  if (a == b || !in_team(a) || !in_team(b)) return false;  // a robot outside the team (a bad message) has no link
  switch (options_.graph) {
    case CommGraph::kAllToAll: return true;
    case CommGraph::kNone: return false;
    case CommGraph::kRing: {
      const auto rank = [&](int id) {
        return static_cast<std::size_t>(std::lower_bound(team_.begin(), team_.end(), id) - team_.begin());
      };
      const std::size_t n = team_.size(), d = (rank(a) + n - rank(b)) % n;
      return d == 1 || d == n - 1;
    }
    case CommGraph::kRange: {
      const auto &pa = positions_.at(a), &pb = positions_.at(b);
      if (pa.empty() || pb.empty()) return false;  // a robot with no image at all
      const auto at = [&](const std::vector<Eigen::Vector3d>& p) -> const Eigen::Vector3d& {
        return p[static_cast<std::size_t>(std::clamp<long>(step - 1, 0, static_cast<long>(p.size()) - 1))];
      };
      return (at(pa) - at(pb)).norm() <= options_.range_m;
    }
  }
  return false;
}

}  // namespace coopnav::vio
