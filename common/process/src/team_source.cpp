#include "coopnav/process/team_source.hpp"

#include <filesystem>

#include "coopnav/datasets/mrclam.hpp"
#include "coopnav/datasets/mrclam_config.hpp"
#include "coopnav/datasets/mrclam_run.hpp"
#include "coopnav/datasets/openvins_stream.hpp"
#include "coopnav/io/scenario.hpp"
#include "coopnav/io/graph_scenario.hpp"
#include "coopnav/io/vio_scenario.hpp"
#include "coopnav/protocol/graph_team.hpp"
#include "coopnav/sim/simulator.hpp"

namespace coopnav::process {

void add_source_options(CLI::App& app, SourceOptions& o) {
  auto* s = app.add_option("--scenario", o.scenario, "scenario YAML (simulation)")->check(CLI::ExistingFile);
  auto* d = app.add_option("--dataset", o.dataset, "dataset directory (UTIAS MRCLAM format)")->check(CLI::ExistingDirectory);
  s->excludes(d);
  app.add_option("--dataset-config", o.dataset_config, "replay and noise configuration (default configs/mrclam/dataset6.yaml)");
  app.add_option("--window", o.window, "START,DURATION: replay this window (s from the dataset's first stamp)")
      ->delimiter(',')
      ->expected(2);
  app.add_flag("--no-landmarks", o.no_landmarks, "dataset: robot-to-robot measurements only (pure CL)");
  app.add_option("--run", o.run, "Monte Carlo run index (selects the noise streams of a simulation)");
}

std::vector<std::string> source_arguments(const SourceOptions& o) {
  std::vector<std::string> a;
  if (!o.scenario.empty()) a.insert(a.end(), {"--scenario", std::filesystem::absolute(o.scenario).string()});
  if (!o.dataset.empty()) a.insert(a.end(), {"--dataset", std::filesystem::absolute(o.dataset).string()});
  if (!o.dataset_config.empty()) a.insert(a.end(), {"--dataset-config", std::filesystem::absolute(o.dataset_config).string()});
  if (o.window.size() == 2) a.insert(a.end(), {"--window", std::to_string(o.window[0]) + "," + std::to_string(o.window[1])});
  if (o.no_landmarks) a.push_back("--no-landmarks");
  a.insert(a.end(), {"--run", std::to_string(o.run)});
  return a;
}

std::vector<int> TeamSource::robot_ids() const {
  std::vector<int> ids;
  for (const auto& r : input.robots) ids.push_back(r.id);
  return ids;
}

namespace {

void keep_only(protocol::RunInput& in, int robot) {
  for (auto& step : in.steps) {
    std::vector<models::OdometrySample> u;
    for (auto& o : step.odometry) {
      if (o.robot == robot) u.push_back(std::move(o));
    }
    std::vector<models::MeasurementSample> z;
    for (auto& m : step.measurements) {
      if (m.observer == robot) z.push_back(std::move(m));
    }
    step.odometry = std::move(u);
    step.measurements = std::move(z);
  }
}

}  // namespace

graph::FormationConfig formation_config(const io::GraphScenario& s) {
  graph::FormationConfig c;
  c.speed = s.speed;
  c.altitude = s.altitude;
  c.lead = s.lead;
  c.imu_rate = s.imu_rate;
  c.duration = s.duration;
  c.pixel_sigma = s.pixel_sigma;
  for (std::size_t r = 0; r < s.sigmas.size(); ++r) {
    const auto& a = s.sigmas[r];
    const graph::RobotErrorSigmas sigmas{a.position, a.velocity, a.attitude_deg, a.drift_deg_hr, a.bias_mg};
    if (r < 2) c.sigmas[r] = sigmas;
    else c.followers.push_back({a.behind, sigmas});
  }
  if (!s.schedule.empty()) {
    c.schedule.clear();
    for (const auto& e : s.schedule) c.schedule.push_back({e.t[0], e.t[1], e.t[2], e.updated - 1, e.partner - 1});
  }
  c.max_in_all = s.max_in_all;
  c.max_in_23 = s.max_in_23;
  c.max_in_12 = s.max_in_12;
  c.landmark_density = s.landmark_density;
  c.relief = s.relief;
  c.bias_compensation = s.bias_compensation;
  c.iterations = s.iterations;
  return c;
}

TeamSource load_team_source(const SourceOptions& o, std::optional<int> only_robot) {
  TeamSource src;
  if (!o.scenario.empty() == !o.dataset.empty()) {
    throw std::invalid_argument("give exactly one of --scenario FILE and --dataset DIR");
  }
  if (!o.scenario.empty() && io::is_graph_scenario(o.scenario)) {
    const io::GraphScenario s = io::load_graph_scenario(o.scenario);
    if (only_robot && (*only_robot < 1 || *only_robot > static_cast<int>(s.sigmas.size())))
      throw std::invalid_argument("robot " + std::to_string(*only_robot) + " is not in scenario " + o.scenario +
                                  " (robots 1.." + std::to_string(s.sigmas.size()) + ")");
    src.name = s.name;
    src.default_algorithm = "graph";
    src.input = protocol::formation_run_input(formation_config(s), s.seed + o.run, s.step, s.horizon_s);
    return src;
  }
  if (!o.scenario.empty() && io::is_vio_scenario(o.scenario)) {
    const io::VioScenario s = io::load_vio_scenario(o.scenario);
    if (only_robot && !s.robots.empty()) {
      const auto ids = s.robot_ids();
      if (std::find(ids.begin(), ids.end(), *only_robot) == ids.end())
        throw std::invalid_argument("robot " + std::to_string(*only_robot) + " is not in scenario " + o.scenario);
    }
    if (s.measurements != "ideal")  // rendered_vio::make_scenario_team renders in process only (`coopnav mc`)
      throw std::invalid_argument("scenario " + o.scenario + ": 'measurements: " + s.measurements +
                                  "' runs in process only (coopnav mc), not in agent processes");
    auto world = std::make_shared<vio_sim::VioTeam>(vio_sim::make_team(s, o.run));
    src.name = s.name;
    src.default_algorithm = "msckf";
    src.input = vio_sim::run_input(*world, only_robot);
    src.vio_world = std::move(world);
    return src;
  }
  if (!o.scenario.empty()) {
    const sim::Simulator sim(io::load_scenario(o.scenario));
    src.name = sim.scenario().name;
    src.default_algorithm = sim.scenario().algorithm;
    if (only_robot) {
      const auto ids = sim.robot_ids();
      if (std::find(ids.begin(), ids.end(), *only_robot) == ids.end()) {
        throw std::invalid_argument("robot " + std::to_string(*only_robot) + " is not in scenario " + o.scenario);
      }
      // Only this robot's sensors, from its own noise streams (bit-identical to its part of the full run).
      protocol::RunInput in;
      in.robots = protocol::initial_robots(sim, o.run);
      in.steps = sim.generate({*only_robot, o.run});
      in.description = protocol::team_description(sim);
      in.team = protocol::team_config(sim);
      in.dt = sim.scenario().dt;
      for (int id : ids) {
        in.truth[id] = sim.truth_trajectory(id);
        for (long k = 0; k <= sim.num_steps(); ++k) {
          if (!sim.in_team(id, k)) {
            in.leave_step[id] = k;
            break;
          }
        }
      }
      src.input = std::move(in);
    } else {
      src.input = protocol::simulated_run(sim, o.run);
    }
    return src;
  }
  if (datasets::is_openvins_stream(o.dataset)) {
    // A recorded OpenVINS stream is one robot's measurements: `coopnav run --dataset` runs it in process.
    throw std::invalid_argument(o.dataset + ": a recorded OpenVINS stream runs in process (`coopnav run --dataset " +
                                o.dataset + "` or `coopnav mc --dataset DIR`), not as agent processes");
  }
  const std::string config = !o.dataset_config.empty()
                                 ? o.dataset_config
                                 : std::string(COOPNAV_SOURCE_DIR_FOR_CONFIGS) + "/configs/mrclam/dataset6.yaml";
  auto cfg = datasets::load_mrclam_config(config);
  if (o.window.size() == 2) {
    cfg.options.start = o.window[0];
    cfg.options.duration = o.window[1];
  }
  if (o.no_landmarks) cfg.options.with_landmarks = false;
  const auto data = datasets::read_mrclam(o.dataset);
  src.name = std::filesystem::path(o.dataset).filename().string() + (cfg.options.with_landmarks ? "" : "_robots_only");
  datasets::MrclamReplayStats stats;
  src.input = datasets::mrclam_run_input(data, cfg.options, &stats);
  src.mrclam_stats = stats;
  if (only_robot) {
    const auto ids = src.robot_ids();
    if (std::find(ids.begin(), ids.end(), *only_robot) == ids.end()) {
      throw std::invalid_argument("robot " + std::to_string(*only_robot) + " is not in dataset " + o.dataset);
    }
    keep_only(src.input, *only_robot);
  }
  return src;
}

}  // namespace coopnav::process
