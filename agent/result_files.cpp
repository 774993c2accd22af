#include "result_files.hpp"

#include "coopnav/io/results.hpp"
#include "coopnav/io/results.hpp"
#include "coopnav/protocol/graph_node.hpp"
#include "coopnav/protocol/msckf_node.hpp"
#include "coopnav/vio_sim/evaluation.hpp"

namespace coopnav::agent {

namespace {

class PlanarFiles final : public ResultFiles {
public:
  PlanarFiles(const process::TeamSource& source, const std::filesystem::path& run_dir, int id, bool append)
      : truth_(source.input.truth.count(id) ? &source.input.truth.at(id) : nullptr),
        files_(run_dir, id, state_dim(source, id), truth_ && !truth_->empty(), append) {
    if (truth_ && truth_->empty()) truth_ = nullptr;
  }
  void start(const protocol::AgentNode& node) override { record(node); }
  void record(const protocol::AgentNode& node) override {
    const auto e = node.estimate();
    // Truth first: an agent killed between two of these writes leaves a truth line without its state line (which
    // the evaluation ignores), never a state line without its truth (which it refuses).
    if (truth_) files_.truth->write_pose2(e.t, truth_->at(static_cast<std::size_t>(e.step)).head<3>());
    files_.estimate.write_pose2(e.t, e.x.head<3>());
    files_.state.write(e.t, e.step, e.x, e.P);
  }

private:
  static int state_dim(const process::TeamSource& source, int id) {
    for (const auto& r : source.input.robots) {
      if (r.id == id) return static_cast<int>(r.x0.size());
    }
    throw std::invalid_argument("robot " + std::to_string(id) + " is not in " + source.name);
  }
  const std::vector<Eigen::VectorXd>* truth_;
  io::AgentFiles files_;
};

class VisualInertialFiles final : public ResultFiles {
public:
  VisualInertialFiles(const process::TeamSource& source, const std::filesystem::path& run_dir, int id)
      : dir_(io::agent_dir(run_dir, id)), evaluate_(simulator(source, id)) {
    std::filesystem::create_directories(dir_);
    estimate_ = std::make_unique<io::TumWriter>(dir_ / "estimate.tum");
    truth_ = std::make_unique<io::TumWriter>(dir_ / "truth.tum");
    state_ = std::make_unique<io::StateCsvWriter>(dir_ / "state.csv", vio::State::kImuSize);
  }
  void start(const protocol::AgentNode&) override {}
  void record(const protocol::AgentNode& node) override {
    const auto& msckf = dynamic_cast<const protocol::VioNode&>(node);
    if (!msckf.last_frame()) return;  // an image before the filter's start
    const auto r = evaluate_.record(static_cast<int>(msckf.step() - 1), msckf.state(), *msckf.last_frame());
    truth_->write_pose3(r.t, r.p_true, r.q_true);  // truth first, as PlanarFiles::record
    estimate_->write_pose3(r.t, r.p_est, r.q_est);
    const auto e = node.estimate();
    state_->write(e.t, e.step, e.x, e.P);
    records_.push_back(r);
  }
  void finish() override { vio_sim::write_records_csv(dir_ / "vio.csv", records_); }

private:
  static const vio_sim::VioSimulator& simulator(const process::TeamSource& source, int id) {
    for (std::size_t i = 0; i < source.vio_world->members.size(); ++i) {
      if (source.vio_world->members[i].id == id) return source.vio_world->sims[i];
    }
    throw std::invalid_argument("robot " + std::to_string(id) + " is not in " + source.name);
  }
  std::filesystem::path dir_;
  vio_sim::FrameEvaluator evaluate_;
  std::unique_ptr<io::TumWriter> estimate_, truth_;
  std::unique_ptr<io::StateCsvWriter> state_;
  std::vector<vio_sim::RunRecord> records_;
};

/// Inertial (the graph method): estimate.tum / truth.tum (3D poses), state.csv (the navigation solution, 15 numbers,
/// and the covariance of its error) per step, and at the end graph.json (the digest of this robot's copy of the
/// graph, its updates, who was left out, what it refused).
class InertialFiles final : public ResultFiles {
public:
  InertialFiles(const process::TeamSource& source, const std::filesystem::path& run_dir, int id)
      : dir_(io::agent_dir(run_dir, id)), truth_(&source.input.truth.at(id)) {
    std::filesystem::create_directories(dir_);
    estimate_ = std::make_unique<io::TumWriter>(dir_ / "estimate.tum");
    truth_file_ = std::make_unique<io::TumWriter>(dir_ / "truth.tum");
    state_ = std::make_unique<io::StateCsvWriter>(dir_ / "state.csv", graph::ErrorIndex::kDim);
  }
  void start(const protocol::AgentNode& node) override { record(node); }
  void record(const protocol::AgentNode& node) override {
    const auto e = node.estimate();
    const auto pose = [](const Eigen::VectorXd& x) {
      const graph::NavState n = data::nav_state(x);
      return std::make_pair(n.p, Eigen::Quaterniond(graph::dcm_body_to_ned(n.euler)));
    };
    const auto [pt, qt] = pose(truth_->at(static_cast<std::size_t>(e.step)));
    truth_file_->write_pose3(e.t, pt, qt);  // truth first, as PlanarFiles::record
    const auto [pe, qe] = pose(e.x);
    estimate_->write_pose3(e.t, pe, qe);
    state_->write(e.t, e.step, e.x, e.P);
    node_ = &dynamic_cast<const protocol::GraphNode&>(node);
  }
  void finish() override {
    if (!node_) return;
    nlohmann::json j;
    j["digest"] = std::to_string(node_->digest());  // a string: JSON readers lose 64-bit integers
    j["graph_updates"] = node_->graph().updates();
    j["graph_nodes"] = node_->graph().size();
    j["graph_cut_tick"] = node_->graph().cut();
    j["updates_made"] = node_->updates_made();
    j["partners_left_out"] = node_->partners_left_out();
    j["refused"] = node_->refused();
    io::write_json_atomic(dir_ / "graph.json", j);
  }

private:
  std::filesystem::path dir_;
  const std::vector<Eigen::VectorXd>* truth_;
  std::unique_ptr<io::TumWriter> estimate_, truth_file_;
  std::unique_ptr<io::StateCsvWriter> state_;
  const protocol::GraphNode* node_ = nullptr;
};

}  // namespace

std::unique_ptr<ResultFiles> make_result_files(const process::TeamSource& source, const std::filesystem::path& run_dir,
                                               int id, bool append) {
  if (source.input.inertial()) {
    if (append) throw std::invalid_argument("--resume: not available for an inertial run (the graph is not in state.csv)");
    return std::make_unique<InertialFiles>(source, run_dir, id);
  }
  if (!source.vio_world) return std::make_unique<PlanarFiles>(source, run_dir, id, append);
  if (append) throw std::invalid_argument("--resume: not available for a visual-inertial run (state.csv holds only the IMU block, not the MSCKF's clones)");
  return std::make_unique<VisualInertialFiles>(source, run_dir, id);
}

}  // namespace coopnav::agent
