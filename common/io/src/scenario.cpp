// Scenario YAML loader. Every value is read through a Field (node + key path + file), so every error names
// the file, the key path, the 1-based line and what was expected; every map is checked for unknown keys.
#include "coopnav/io/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>

#include "coopnav/models/angles.hpp"
#include "coopnav/models/measurement_models.hpp"
#include "yaml_field.hpp"

namespace coopnav::io {

namespace {
std::string compose(const std::string& file, const std::string& key_path, int line, const std::string& what) {
  std::ostringstream os;
  os << file;
  if (line > 0) os << ":" << line;
  os << ": ";
  if (!key_path.empty()) os << key_path << ": ";
  os << what;
  return os.str();
}
}  // namespace

ConfigError::ConfigError(std::string file, std::string key_path, int line, const std::string& what)
    : std::runtime_error(compose(file, key_path, line, what)),
      file_(std::move(file)),
      key_path_(std::move(key_path)),
      line_(line),
      detail_(what) {}

namespace {

using models::MeasurementKind;
using detail::Field;

constexpr double kStepTolerance = 1e-9;  // relative slack when converting times to integer steps

std::string join_ids(const std::vector<int>& ids) {
  std::string s;
  for (int id : ids) s += (s.empty() ? "" : ", ") + std::to_string(id);
  return s;
}

/// An id (1..999) not in `seen` (id -> line of its first definition), then recorded there.
int unique_id(const Field& f, std::map<int, int>& seen, const char* what) {
  const int id = f.robot_id();
  if (auto it = seen.find(id); it != seen.end()) {
    f.fail("duplicate " + std::string(what) + " id " + std::to_string(id) + " (first defined at line " +
           std::to_string(it->second) + ")");
  }
  seen[id] = f.line();
  return id;
}

/// A time that must be a positive multiple of dt; returns the number of steps.
long steps_of(const Field& f, double value, double dt, const char* what) {
  const double ratio = value / dt;
  const double rounded = std::round(ratio);
  if (rounded < 1.0 || std::abs(ratio - rounded) > kStepTolerance * std::max(1.0, ratio)) {
    std::ostringstream os;
    os << "expected " << what << " to be a positive multiple of dt = " << dt << " s, got " << value;
    f.fail(os.str());
  }
  return static_cast<long>(rounded);
}
/// First step k with k dt >= t.
long first_step_at_or_after(double t, double dt) {
  return static_cast<long>(std::ceil(t / dt - kStepTolerance * std::max(1.0, t / dt)));
}

nlohmann::json yaml_to_json(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Map: {
      nlohmann::json j = nlohmann::json::object();
      for (auto it = n.begin(); it != n.end(); ++it) j[it->first.Scalar()] = yaml_to_json(it->second);
      return j;
    }
    case YAML::NodeType::Sequence: {
      nlohmann::json j = nlohmann::json::array();
      for (const auto& e : n) j.push_back(yaml_to_json(e));
      return j;
    }
    case YAML::NodeType::Scalar: {
      if (n.Tag() == "!") return n.Scalar();  // quoted: keep as text
      const std::string& s = n.Scalar();
      if (s == "true" || s == "false") return s == "true";
      try {
        return n.as<long long>();
      } catch (const YAML::Exception&) {
      }
      try {
        const double d = n.as<double>();
        if (std::isfinite(d)) return d;
      } catch (const YAML::Exception&) {
      }
      return s;
    }
    default: return nullptr;
  }
}

class Parser {
public:
  Parser(const YAML::Node& root, std::string file) : file_(std::move(file)), root_(root, "", file_, 1) {}

  Scenario parse() {
    if (!root_.is_map()) root_.fail("expected the scenario to be a map with keys name, seed, dt, duration, robots, ...");
    root_.allow_keys({"name", "seed", "dt", "duration", "initial_estimate", "robots", "landmarks", "schedule",
                      "algorithm", "algorithm_options"});
    s_.source_file = file_;
    s_.name = root_.req("name").str();
    s_.seed = static_cast<std::uint64_t>(root_.req("seed").integer_at_least(0));
    s_.dt = root_.req("dt").positive();
    {
      const Field f = root_.req("duration");
      s_.duration = f.positive();
      s_.num_steps = static_cast<long>(std::llround(s_.duration / s_.dt));
      if (s_.num_steps < 1) f.fail("expected duration >= dt");
    }
    if (auto f = root_.opt("initial_estimate")) s_.initial_estimate = f->one_of({"sampled", "truth"});
    if (auto f = root_.opt("algorithm")) s_.algorithm = f->str();
    if (auto f = root_.opt("algorithm_options")) {
      f->expect_map();
      s_.algorithm_options = yaml_to_json(f->node());
    }
    parse_robots(root_.req("robots"));
    if (auto f = root_.opt("landmarks")) parse_landmarks(*f);
    if (auto f = root_.opt("schedule")) {
      for (const Field& e : f->seq()) parse_schedule_entry(e);
    }
    return std::move(s_);
  }

private:
  Eigen::Vector3d pose3(const Field& f) const {
    f.expect_map();
    f.allow_keys({"x", "y", "heading_deg"});
    return Eigen::Vector3d(f.req("x").number(), f.req("y").number(),
                           models::wrap_angle(models::deg2rad(f.req("heading_deg").number())));
  }
  Eigen::Vector3d sigma3(const Field& f) const {
    f.expect_map();
    f.allow_keys({"x", "y", "heading_deg"});
    return Eigen::Vector3d(f.req("x").non_negative(), f.req("y").non_negative(),
                           models::deg2rad(f.req("heading_deg").non_negative()));
  }

  void parse_robots(const Field& robots) {
    const auto list = robots.seq();
    if (list.empty()) robots.fail("expected at least one robot");
    std::map<int, int> seen;  // id -> line
    for (const Field& r : list) {
      r.expect_map();
      r.allow_keys({"id", "initial_pose", "initial_sigma", "motion", "odometry_noise", "measurement_noise", "leave_at"});
      RobotConfig rc;
      rc.id = unique_id(r.req("id"), seen, "robot");
      rc.initial_pose = pose3(r.req("initial_pose"));
      if (auto f = r.opt("initial_sigma")) rc.initial_sigma = sigma3(*f);
      {
        const Field n = r.req("odometry_noise");
        n.allow_keys({"speed_fraction", "speed_abs", "turn_rate_deg"});
        if (auto f = n.opt("speed_fraction")) rc.odometry_noise.speed_fraction = f->non_negative();
        if (auto f = n.opt("speed_abs")) rc.odometry_noise.speed_abs = f->non_negative();
        rc.odometry_noise.turn_rate_sigma = models::deg2rad(n.req("turn_rate_deg").non_negative());
      }
      if (auto f = r.opt("measurement_noise")) parse_sensor_noise(*f, rc);
      if (auto f = r.opt("leave_at")) rc.leave_at = f->positive();
      rc.motion = parse_motion(r.req("motion"), rc);
      s_.robots.push_back(std::move(rc));
    }
    std::sort(s_.robots.begin(), s_.robots.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
  }

  void parse_sensor_noise(const Field& f, RobotConfig& rc) const {
    f.expect_map();
    std::vector<std::string> kinds;
    for (auto k : models::all_measurement_kinds()) kinds.push_back(models::to_string(k));
    f.allow_keys(kinds);
    for (auto k : models::all_measurement_kinds()) {
      auto entry = f.opt(models::to_string(k));
      if (!entry) continue;
      entry->expect_map();
      const auto& comps = models::measurement_components(k);
      std::vector<std::string> keys;
      for (const auto& c : comps) keys.push_back(c.is_angle ? std::string(c.name) + "_deg" : std::string(c.name));
      entry->allow_keys(keys);
      SensorNoise sig(static_cast<Eigen::Index>(comps.size()));
      for (std::size_t i = 0; i < comps.size(); ++i) {
        const double v = entry->req(keys[i]).non_negative();
        sig(static_cast<Eigen::Index>(i)) = comps[i].is_angle ? models::deg2rad(v) : v;
      }
      rc.sensor_noise[k] = sig;
    }
  }

  MotionSpec parse_motion(const Field& f, const RobotConfig& rc) const {
    f.expect_map();
    MotionSpec m;
    const Field type = f.req("type");
    const std::string t = type.str();
    if (t == "constant") {
      f.allow_keys({"type", "speed", "turn_rate_deg"});
      m.type = MotionSpec::Type::Constant;
      m.speed = f.req("speed").number();
      m.turn_rate = models::deg2rad(f.req("turn_rate_deg").number());
    } else if (t == "segments") {
      f.allow_keys({"type", "segments", "repeat"});
      m.type = MotionSpec::Type::Segments;
      if (auto r = f.opt("repeat")) m.repeat = r->boolean();
      const Field segs = f.req("segments");
      for (const Field& s : segs.seq()) {
        s.expect_map();
        s.allow_keys({"duration", "speed", "turn_rate_deg"});
        m.segments.push_back({s.req("duration").positive(), s.req("speed").number(),
                              models::deg2rad(s.req("turn_rate_deg").number())});
      }
      if (m.segments.empty()) segs.fail("expected at least one segment");
    } else if (t == "random_walk") {
      f.allow_keys({"type", "speed", "max_turn_rate_deg", "change_every", "box"});
      m.type = MotionSpec::Type::RandomWalk;
      m.speed = f.req("speed").non_negative();
      m.max_turn_rate = models::deg2rad(f.req("max_turn_rate_deg").positive());
      if (auto c = f.opt("change_every")) m.change_every = c->positive();
      const Field box = f.req("box");
      box.allow_keys({"x_min", "x_max", "y_min", "y_max"});
      m.box_min = {box.req("x_min").number(), box.req("y_min").number()};
      m.box_max = {box.req("x_max").number(), box.req("y_max").number()};
      if (!(m.box_min.x() < m.box_max.x())) box.req("x_max").fail("expected x_max > x_min");
      if (!(m.box_min.y() < m.box_max.y())) box.req("y_max").fail("expected y_max > y_min");
      const Eigen::Vector2d p = rc.initial_pose.head<2>();
      if ((p.array() < m.box_min.array()).any() || (p.array() > m.box_max.array()).any()) {
        box.fail("expected the robot's initial_pose to lie inside the box");
      }
    } else {
      type.fail("expected one of constant, segments, random_walk, got '" + t + "'");
    }
    return m;
  }

  void parse_landmarks(const Field& f) {
    std::map<int, int> seen;
    for (const Field& l : f.seq()) {
      l.expect_map();
      l.allow_keys({"id", "x", "y", "sigma"});
      Landmark lm;
      const Field id = l.req("id");
      lm.id = unique_id(id, seen, "landmark");
      if (s_.robot_index(lm.id) >= 0) {
        id.fail("landmark id " + std::to_string(lm.id) + " is also a robot id; ids must be distinct");
      }
      lm.position = {l.req("x").number(), l.req("y").number()};
      if (auto sg = l.opt("sigma")) lm.sigma = sg->non_negative();
      s_.landmarks.push_back(lm);
    }
    std::sort(s_.landmarks.begin(), s_.landmarks.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
  }

  int robot_ref(const Field& f) const {
    const int id = f.robot_id();
    if (s_.robot_index(id) < 0) f.fail("unknown robot id " + std::to_string(id) + " (robots are " + join_ids(s_.robot_ids()) + ")");
    return id;
  }

  /// from / to / period of an entry, converted to steps.
  template <class Entry>
  void parse_window(const Field& e, Entry& out) const {
    out.from = 0.0;
    if (auto f = e.opt("from")) out.from = f->non_negative();
    out.to = std::numeric_limits<double>::infinity();
    if (auto f = e.opt("to")) {
      out.to = f->number();
      if (!(out.to > out.from)) f->fail("expected to > from (" + std::to_string(out.from) + ")");
    }
    out.period = s_.dt;
    out.period_steps = 1;
    if (auto f = e.opt("period")) {
      out.period = f->positive();
      out.period_steps = steps_of(*f, out.period, s_.dt, "period");
    }
    out.first_step = std::max(1L, first_step_at_or_after(out.from, s_.dt));
    out.end_step = std::isinf(out.to) ? s_.num_steps + 1 : first_step_at_or_after(out.to, s_.dt);
    out.line = e.line();
  }

  void require_noise(const Field& kind_field, int observer, MeasurementKind kind) const {
    const RobotConfig& rc = s_.robot(observer);
    if (!rc.sensor_noise.count(kind)) {
      kind_field.fail("robot " + std::to_string(observer) + " has no measurement_noise." + models::to_string(kind) +
                      " (every kind a robot measures needs its noise sigmas)");
    }
  }

  void parse_schedule_entry(const Field& e) {
    e.expect_map();
    if (e.has("random_graph")) {
      parse_random_graph(e);
      return;
    }
    e.allow_keys({"observer", "kind", "target", "targets", "from", "to", "period", "alternate_every"});
    ScheduleEntry s;
    s.observer = robot_ref(e.req("observer"));
    const Field kind = e.req("kind");
    s.kind = kind.kind();
    require_noise(kind, s.observer, s.kind);

    std::vector<Field> target_fields;
    if (e.has("target") && e.has("targets")) e.req("targets").fail("give either target or targets, not both");
    if (auto t = e.opt("target")) target_fields.push_back(*t);
    if (auto t = e.opt("targets")) {
      target_fields = t->seq();
      if (target_fields.empty()) t->fail("expected at least one target");
    }
    const bool absolute = s.kind == MeasurementKind::AbsolutePosition;
    const bool landmark = s.kind == MeasurementKind::KnownLandmark;
    if (absolute && !target_fields.empty()) {
      e.req(e.has("target") ? "target" : "targets").fail("absolute_position takes no target");
    }
    if (!absolute && target_fields.empty()) {
      e.fail_at("target", std::string(landmark ? "landmark" : "robot") + " target(s) required for kind " +
                           models::to_string(s.kind));
    }
    for (const Field& t : target_fields) {
      int id = 0;
      if (landmark) {
        id = t.robot_id();
        if (!s_.find_landmark(id)) {
          std::vector<int> ids;
          for (const auto& l : s_.landmarks) ids.push_back(l.id);
          t.fail("unknown landmark id " + std::to_string(id) + " (landmarks are " + join_ids(ids) + ")");
        }
      } else {
        id = robot_ref(t);
        if (id == s.observer) t.fail("a robot cannot measure itself (observer " + std::to_string(id) + ")");
      }
      if (std::find(s.targets.begin(), s.targets.end(), id) != s.targets.end()) {
        t.fail("target " + std::to_string(id) + " listed twice");
      }
      s.targets.push_back(id);
    }
    parse_window(e, s);
    if (auto f = e.opt("alternate_every")) {
      s.alternate_every = f->positive();
      s.alternate_steps = steps_of(*f, *s.alternate_every, s_.dt, "alternate_every");
      if (s.targets.size() < 2) f->fail("alternate_every needs at least two targets");
    }
    s_.schedule.push_back(std::move(s));
  }

  void parse_random_graph(const Field& e) {
    e.allow_keys({"random_graph", "from", "to", "period"});
    const Field g = e.req("random_graph");
    g.allow_keys({"probability", "kinds", "observers", "targets"});
    RandomGraphEntry r;
    {
      const Field p = g.req("probability");
      r.probability = p.non_negative();
      if (r.probability > 1.0) p.fail("expected a probability in [0, 1], got '" + p.str() + "'");
    }
    const Field kinds = g.req("kinds");
    const auto kind_fields = kinds.seq();
    if (kind_fields.empty()) kinds.fail("expected at least one kind");
    for (const Field& k : kind_fields) {
      const MeasurementKind kind = k.kind();
      if (!models::is_relative(kind)) k.fail(std::string("expected a relative kind (robot to robot), got ") + models::to_string(kind));
      r.kinds.push_back(kind);
    }
    auto id_list = [&](const char* key) {
      std::vector<int> ids;
      if (auto f = g.opt(key)) {
        for (const Field& i : f->seq()) ids.push_back(robot_ref(i));
      } else {
        ids = s_.robot_ids();
      }
      std::sort(ids.begin(), ids.end());
      ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
      return ids;
    };
    r.observers = id_list("observers");
    r.targets = id_list("targets");
    for (int a : r.observers) {
      for (std::size_t i = 0; i < r.kinds.size(); ++i) require_noise(kind_fields[i], a, r.kinds[i]);
    }
    parse_window(e, r);
    s_.random_graphs.push_back(std::move(r));
  }

  std::string file_;
  Field root_;
  Scenario s_;
};

}  // namespace

void check_yaml_characters(const std::string& text, const std::string& file_name) {
  int line = 1;
  std::size_t line_start = 0;
  const auto fail = [&](std::size_t i, const std::string& what) {
    std::ostringstream os;
    os << "column " << (i - line_start + 1) << ": " << what << " (YAML allows UTF-8 text of printable characters)";
    throw ConfigError(file_name, "", line, os.str());
  };
  const auto byte = [](unsigned char b) {
    std::ostringstream os;
    os << "0x" << std::hex << static_cast<int>(b);
    return os.str();
  };
  for (std::size_t i = 0; i < text.size();) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x80) {
      if (c == '\n') {
        ++line;
        line_start = i + 1;
      } else if ((c < 0x20 && c != '\t' && c != '\r') || c == 0x7f) {
        fail(i, "control character " + byte(c));
      }
      ++i;
      continue;
    }
    // A UTF-8 sequence: 2, 3 or 4 bytes, no overlong form, no surrogate, at most U+10FFFF.
    const int n = c >= 0xf0 ? 4 : c >= 0xe0 ? 3 : c >= 0xc0 ? 2 : 0;
    if (n == 0 || c > 0xf4 || i + n > text.size()) fail(i, "invalid UTF-8 byte " + byte(c));
    std::uint32_t cp = c & (0x7f >> n);
    for (int k = 1; k < n; ++k) {
      const auto t = static_cast<unsigned char>(text[i + k]);
      if ((t & 0xc0) != 0x80) fail(i, "invalid UTF-8 sequence at byte " + byte(c));
      cp = (cp << 6) | (t & 0x3f);
    }
    const std::uint32_t min = n == 2 ? 0x80 : n == 3 ? 0x800 : 0x10000;
    if (cp < min || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff)) fail(i, "invalid UTF-8 sequence");
    if ((cp >= 0x80 && cp <= 0x9f && cp != 0x85) || cp == 0xfffe || cp == 0xffff) {
      std::ostringstream os;
      os << "non-printable character U+" << std::hex << std::uppercase << cp;
      fail(i, os.str());
    }
    i += n;
  }
}

namespace {

Scenario parse_root(const std::string& text, const std::string& file_name) {
  check_yaml_characters(text, file_name);
  return Parser(detail::load_yaml(text, file_name), file_name).parse();
}

}  // namespace

std::vector<int> ScheduleEntry::targets_at(long k) const {
  if (!active_at(k)) return {};
  if (!alternate_steps) return targets;
  const long slot = (k - first_step) / *alternate_steps;
  return {targets[static_cast<std::size_t>(slot % static_cast<long>(targets.size()))]};
}

bool ScheduleEntry::active_at(long k) const {
  return k >= first_step && k < end_step && (k - first_step) % period_steps == 0;
}

bool RandomGraphEntry::active_at(long k) const {
  return k >= first_step && k < end_step && (k - first_step) % period_steps == 0;
}

const RobotConfig& Scenario::robot(int id) const {
  const int i = robot_index(id);
  if (i < 0) throw std::out_of_range("scenario '" + name + "' has no robot " + std::to_string(id));
  return robots[static_cast<std::size_t>(i)];
}

int Scenario::robot_index(int id) const {
  for (std::size_t i = 0; i < robots.size(); ++i) {
    if (robots[i].id == id) return static_cast<int>(i);
  }
  return -1;
}

const Landmark* Scenario::find_landmark(int id) const {
  for (const auto& l : landmarks) {
    if (l.id == id) return &l;
  }
  return nullptr;
}

const Landmark& Scenario::landmark(int id) const {
  const Landmark* l = find_landmark(id);
  if (!l) throw std::out_of_range("scenario '" + name + "' has no landmark " + std::to_string(id));
  return *l;
}

std::vector<int> Scenario::robot_ids() const {
  std::vector<int> ids;
  for (const auto& r : robots) ids.push_back(r.id);
  return ids;
}

Scenario load_scenario(const std::string& path) {
  return parse_root(detail::read_config_file(path, "scenario file"), path);
}

Scenario parse_scenario(const std::string& yaml_text, const std::string& file_name) {
  return parse_root(yaml_text, file_name);
}

nlohmann::json to_json(const Scenario& s) {
  using nlohmann::json;
  json j;
  j["name"] = s.name;
  j["source_file"] = s.source_file;
  j["seed"] = s.seed;
  j["dt"] = s.dt;
  j["duration"] = s.duration;
  j["num_steps"] = s.num_steps;
  j["initial_estimate"] = s.initial_estimate;
  j["algorithm"] = s.algorithm;
  j["algorithm_options"] = s.algorithm_options;
  json robots = json::array();
  for (const auto& r : s.robots) {
    json jr;
    jr["id"] = r.id;
    jr["initial_pose"] = {r.initial_pose.x(), r.initial_pose.y(), r.initial_pose.z()};
    jr["initial_sigma"] = {r.initial_sigma.x(), r.initial_sigma.y(), r.initial_sigma.z()};
    jr["odometry_noise"] = {{"speed_fraction", r.odometry_noise.speed_fraction},
                            {"speed_abs", r.odometry_noise.speed_abs},
                            {"turn_rate_sigma", r.odometry_noise.turn_rate_sigma}};
    json noise = json::object();
    for (const auto& [kind, sig] : r.sensor_noise) noise[models::to_string(kind)] = std::vector<double>(sig.data(), sig.data() + sig.size());
    jr["measurement_noise"] = noise;
    if (r.leave_at) jr["leave_at"] = *r.leave_at;
    robots.push_back(jr);
  }
  j["robots"] = robots;
  json lms = json::array();
  for (const auto& l : s.landmarks) lms.push_back({{"id", l.id}, {"x", l.position.x()}, {"y", l.position.y()}, {"sigma", l.sigma}});
  j["landmarks"] = lms;
  json sched = json::array();
  for (const auto& e : s.schedule) {
    json je{{"observer", e.observer}, {"kind", models::to_string(e.kind)}, {"targets", e.targets},
            {"first_step", e.first_step}, {"end_step", e.end_step}, {"period_steps", e.period_steps}};
    if (e.alternate_steps) je["alternate_steps"] = *e.alternate_steps;
    sched.push_back(je);
  }
  for (const auto& g : s.random_graphs) {
    json kinds = json::array();
    for (auto k : g.kinds) kinds.push_back(models::to_string(k));
    sched.push_back({{"random_graph", {{"probability", g.probability}, {"kinds", kinds}, {"observers", g.observers},
                                       {"targets", g.targets}}},
                     {"first_step", g.first_step}, {"end_step", g.end_step}, {"period_steps", g.period_steps}});
  }
  j["schedule"] = sched;
  return j;
}

}  // namespace coopnav::io
