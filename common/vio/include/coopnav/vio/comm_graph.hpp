// Who talks to whom at an image in DISC-VIO: Zhu et al., "Cooperative Visual-Inertial Odometry" (ICRA 2021),
// Sec. IV-B: at its k-th image robot i hears the features of its *communication neighbours* only, and asks only
// them about a common feature (N_f holds the robots i heard). The paper's simulations (Sec. V) link every robot;
// the ring and the radio range are ours, to see what fewer links cost. One decision, CommLinks::linked, used by the
// in-process team (vio_sim::run_disc_team) and by every robot node over a Bus (protocol/disc_vio_node.hpp), so both
// give the same run. Links are symmetric.
#pragma once

#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

namespace coopnav::vio {

enum class CommGraph {
  kAllToAll,  ///< "all"
  kRing,      ///< "ring": ids in ascending order, each robot linked to the previous and the next (cyclic); N <= 3: all
  kRange,     ///< "range": robots whose true positions at that image are at most range_m apart
  kNone,      ///< "none": no links, every robot is the independent MSCKF
};

/// "all", "ring", "range", "none"; std::invalid_argument naming the accepted names otherwise.
CommGraph comm_graph_from_string(const std::string& name);
std::string to_string(CommGraph graph);

struct CommGraphOptions {
  CommGraph graph = CommGraph::kAllToAll;
  double range_m = 5.0;  ///< kRange: the radius (m), > 0 and finite
};

/// std::invalid_argument naming range_m when graph is kRange and range_m is not a finite number > 0.
void validate(const CommGraphOptions& options);

/// The links of one run: the graph, the team, and (kRange) every robot's true position at its image of each step.
class CommLinks {
public:
  /// team: every member's id (the ring's order is ascending id, whatever the order here). positions (kRange only,
  /// else ignored): robot id -> its true position at its image of step s at index s - 1; after its last image a
  /// robot stays where it was last seen (a robot with none is never linked). Throws std::invalid_argument for bad
  /// options (validate) or, with kRange, a member missing from `positions`.
  CommLinks(CommGraphOptions options, std::vector<int> team, std::map<int, std::vector<Eigen::Vector3d>> positions = {});

  /// Whether robots a and b (ids of the team) can talk at step `step` (1-based, the image of frame step - 1);
  /// false for a == b.
  bool linked(long step, int a, int b) const;
  const CommGraphOptions& options() const { return options_; }

private:
  CommGraphOptions options_;
  std::vector<int> team_;  ///< ascending
  std::map<int, std::vector<Eigen::Vector3d>> positions_;
};

}  // namespace coopnav::vio
