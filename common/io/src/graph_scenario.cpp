#include "coopnav/io/graph_scenario.hpp"

#include "yaml_field.hpp"

namespace coopnav::io {

namespace {

using detail::Field;

GraphScenario parse(const YAML::Node& node, const std::string& file) {
  const Field root(node, "", file, 1);
  if (!root.is_map()) root.fail("expected the scenario to be a map with keys name, type, seed, ...");
  root.allow_keys({"name", "type", "seed", "duration", "step", "formation", "camera", "robots", "schedule", "matches",
                   "scene", "update", "graph"});
  root.req("type").one_of({"graph"});
  GraphScenario s;
  s.source_file = file;
  s.name = root.req("name").str();
  s.seed = static_cast<std::uint64_t>(root.req("seed").integer_at_least(0));
  if (auto f = root.opt("duration")) s.duration = f->positive();
  if (auto f = root.opt("step")) s.step = f->positive();
  if (auto f = root.opt("formation")) {
    f->allow_keys({"speed", "altitude", "lead", "imu_rate"});
    if (auto g = f->opt("speed")) s.speed = g->positive();
    if (auto g = f->opt("altitude")) s.altitude = g->positive();
    if (auto g = f->opt("lead")) s.lead = g->non_negative();
    if (auto g = f->opt("imu_rate")) s.imu_rate = g->positive();
  }
  if (auto f = root.opt("camera")) {
    f->allow_keys({"pixel_sigma"});
    if (auto g = f->opt("pixel_sigma")) s.pixel_sigma = g->positive();
  }
  if (auto f = root.opt("robots")) {
    const auto list = f->seq();
    if (list.size() < 2) f->fail("expected robot I, robot II and any followers (at least two), got " + std::to_string(list.size()));
    s.sigmas.resize(list.size(), GraphRobotSigmas{100.0, 0.3, 0.1, 10.0, 10.0});
    for (std::size_t r = 0; r < list.size(); ++r) {
      const Field& g = list[r];
      if (r < 2) g.allow_keys({"position", "velocity", "attitude_deg", "drift_deg_hr", "bias_mg"});
      else g.allow_keys({"position", "velocity", "attitude_deg", "drift_deg_hr", "bias_mg", "behind"});
      GraphRobotSigmas& x = s.sigmas[r];
      if (auto h = g.opt("position")) x.position = h->positive();
      if (auto h = g.opt("velocity")) x.velocity = h->positive();
      if (auto h = g.opt("attitude_deg")) x.attitude_deg = h->positive();
      if (auto h = g.opt("drift_deg_hr")) x.drift_deg_hr = h->positive();
      if (auto h = g.opt("bias_mg")) x.bias_mg = h->positive();
      if (auto h = g.opt("behind")) x.behind = h->positive();
    }
  }
  if (auto f = root.opt("schedule")) {
    const int robots = static_cast<int>(s.sigmas.size());
    for (const Field& e : f->seq()) {
      GraphEvent ev;
      std::optional<Field> times;
      if (e.node().IsSequence()) {
        times = e;
      } else {
        e.allow_keys({"updated", "partner", "t"});
        ev.updated = static_cast<int>(e.req("updated").integer_at_least(1));
        ev.partner = static_cast<int>(e.req("partner").integer_at_least(1));
        if (ev.updated > robots || ev.partner > robots || ev.updated == ev.partner)
          e.fail("expected two different robots among ids 1.." + std::to_string(robots));
        times = e.req("t");
      }
      const auto t = times->seq();
      if (t.size() != 3) times->fail("expected [t1, t2, t3] (s)");
      ev.t = {t[0].positive(), t[1].positive(), t[2].positive()};
      if (!(ev.t[0] < ev.t[1] && ev.t[1] < ev.t[2] && ev.t[2] <= s.duration)) times->fail("expected t1 < t2 < t3 <= duration");
      if (!s.schedule.empty() && ev.t[2] < s.schedule.back().t[2]) e.fail("expected the measurements in t3 order");
      s.schedule.push_back(ev);
    }
  }
  if (auto f = root.opt("matches")) {
    f->allow_keys({"max_in_all", "max_in_23", "max_in_12"});
    if (auto g = f->opt("max_in_all")) s.max_in_all = static_cast<int>(g->integer_at_least(0));
    if (auto g = f->opt("max_in_23")) s.max_in_23 = static_cast<int>(g->integer_at_least(0));
    if (auto g = f->opt("max_in_12")) s.max_in_12 = static_cast<int>(g->integer_at_least(0));
  }
  if (auto f = root.opt("scene")) {
    f->allow_keys({"landmark_density", "relief"});
    if (auto g = f->opt("landmark_density")) s.landmark_density = g->positive();
    if (auto g = f->opt("relief")) s.relief = g->non_negative();
  }
  if (auto f = root.opt("graph")) {
    f->allow_keys({"horizon_s"});
    if (auto g = f->opt("horizon_s")) s.horizon_s = g->non_negative();
  }
  if (auto f = root.opt("update")) {
    f->allow_keys({"bias_compensation", "iterations"});
    if (auto g = f->opt("bias_compensation")) s.bias_compensation = g->boolean();
    if (auto g = f->opt("iterations")) s.iterations = static_cast<int>(g->integer_at_least(1));
  }
  return s;
}

}  // namespace

bool is_graph_scenario(const std::string& path) {
  const YAML::Node root = detail::load_yaml(detail::read_config_file(path, "scenario file"), path);
  return root.IsMap() && root["type"].IsDefined() && root["type"].IsScalar() && root["type"].Scalar() == "graph";
}

GraphScenario parse_graph_scenario(const std::string& yaml_text, const std::string& file_name) {
  check_yaml_characters(yaml_text, file_name);
  return parse(detail::load_yaml(yaml_text, file_name), file_name);
}

GraphScenario load_graph_scenario(const std::string& path) {
  return parse_graph_scenario(detail::read_config_file(path, "scenario file"), path);
}

nlohmann::json to_json(const GraphScenario& s) {
  nlohmann::json j;
  j["name"] = s.name;
  j["type"] = "graph";
  j["seed"] = s.seed;
  j["duration"] = s.duration;
  j["step"] = s.step;
  j["formation"] = {{"speed", s.speed}, {"altitude", s.altitude}, {"lead", s.lead}, {"imu_rate", s.imu_rate}};
  j["camera"] = {{"pixel_sigma", s.pixel_sigma}};
  for (std::size_t r = 0; r < s.sigmas.size(); ++r) {
    const auto& x = s.sigmas[r];
    nlohmann::json e = {{"position", x.position}, {"velocity", x.velocity}, {"attitude_deg", x.attitude_deg},
                        {"drift_deg_hr", x.drift_deg_hr}, {"bias_mg", x.bias_mg}};
    if (r >= 2) e["behind"] = x.behind;
    j["robots"].push_back(e);
  }
  j["schedule"] = nlohmann::json::array();
  for (const auto& e : s.schedule) j["schedule"].push_back({{"updated", e.updated}, {"partner", e.partner}, {"t", e.t}});
  j["matches"] = {{"max_in_all", s.max_in_all}, {"max_in_23", s.max_in_23}, {"max_in_12", s.max_in_12}};
  j["scene"] = {{"landmark_density", s.landmark_density}, {"relief", s.relief}};
  j["update"] = {{"bias_compensation", s.bias_compensation}, {"iterations", s.iterations}};
  j["graph"] = {{"horizon_s", s.horizon_s}};
  return j;
}

}  // namespace coopnav::io
