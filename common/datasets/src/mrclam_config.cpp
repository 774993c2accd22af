#include "coopnav/datasets/mrclam_config.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

namespace coopnav::datasets {

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

class Node {
public:
  Node(YAML::Node n, std::string path, const std::string* file, int parent_line)
      : n_(std::move(n)), path_(std::move(path)), file_(file) {
    const auto m = n_.Mark();
    line_ = m.is_null() || m.line < 0 ? parent_line : m.line + 1;
  }
  [[noreturn]] void fail(const std::string& what) const { throw io::ConfigError(*file_, path_, line_, what); }
  std::string child_path(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

  void require_map() const {
    if (!n_.IsMap()) fail("expected a mapping");
  }
  void allow_only(const std::set<std::string>& keys) const {
    require_map();
    for (auto it = n_.begin(); it != n_.end(); ++it) {
      const auto key = it->first.as<std::string>();
      if (!keys.count(key)) {
        std::string valid;
        for (const auto& k : keys) valid += (valid.empty() ? "" : ", ") + k;
        const auto m = it->first.Mark();
        throw io::ConfigError(*file_, child_path(key), m.is_null() ? line_ : m.line + 1,
                              "unknown key (valid: " + valid + ")");
      }
    }
  }
  bool has(const std::string& key) const { return n_[key].IsDefined() && !n_[key].IsNull(); }
  Node at(const std::string& key) const {
    if (!n_[key].IsDefined()) fail("missing required key '" + key + "'");
    return Node(n_[key], child_path(key), file_, line_);
  }
  double number(double min, double max, bool open_min = false) const {
    if (!n_.IsScalar()) fail("expected a number");
    double v = 0.0;
    try {
      v = n_.as<double>();
    } catch (const YAML::Exception&) {
      fail("expected a number, got '" + n_.Scalar() + "'");
    }
    if (!std::isfinite(v) || v < min || v > max || (open_min && v == min)) {
      std::ostringstream s;
      s << "expected a finite number in " << (open_min ? "(" : "[") << min << ", " << max << "], got '"
        << n_.Scalar() << "'";
      fail(s.str());
    }
    return v;
  }
  bool boolean() const {
    if (!n_.IsScalar()) fail("expected true or false");
    try {
      return n_.as<bool>();
    } catch (const YAML::Exception&) {
      fail("expected true or false, got '" + n_.Scalar() + "'");
    }
  }
  std::string text() const {
    if (!n_.IsScalar()) fail("expected a string");
    return n_.Scalar();
  }
  const YAML::Node& raw() const { return n_; }
  int line() const { return line_; }
  const std::string& path() const { return path_; }

private:
  YAML::Node n_;
  std::string path_;
  const std::string* file_;
  int line_ = 0;
};

constexpr double kBig = 1e9;

}  // namespace

MrclamConfig parse_mrclam_config(const std::string& text, const std::string& file_name) {
  io::check_yaml_characters(text, file_name);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw io::ConfigError(file_name, "", e.mark.is_null() ? 0 : e.mark.line + 1, "invalid YAML: " + e.msg);
  }
  const Node top(root, "", &file_name, 1);
  if (!root.IsMap()) top.fail("expected a mapping with keys noise, replay, ...");
  top.allow_only({"dataset", "provenance", "noise", "replay", "estimates"});
  MrclamConfig c;
  auto& o = c.options;
  if (top.has("dataset")) c.dataset = top.at("dataset").text();

  const Node noise = top.at("noise");
  noise.allow_only({"odometry", "range", "bearing_deg"});
  const Node od = noise.at("odometry");
  od.allow_only({"v_abs", "v_fraction", "omega_abs_deg", "omega_fraction"});
  o.noise.odometry.v_abs = od.at("v_abs").number(0.0, kBig);
  o.noise.odometry.v_fraction = od.at("v_fraction").number(0.0, kBig);
  o.noise.odometry.omega_abs = od.at("omega_abs_deg").number(0.0, kBig) * kDeg;
  o.noise.odometry.omega_fraction = od.at("omega_fraction").number(0.0, kBig);
  if (o.noise.odometry.v_abs == 0.0) od.at("v_abs").fail("must be > 0 (Q must be positive definite at v = 0)");
  if (o.noise.odometry.omega_abs == 0.0) od.at("omega_abs_deg").fail("must be > 0 (Q must be positive definite at omega = 0)");
  o.noise.range_sigma = noise.at("range").number(0.0, kBig, true);
  o.noise.bearing_sigma = noise.at("bearing_deg").number(0.0, 180.0, true) * kDeg;

  if (top.has("replay")) {
    const Node r = top.at("replay");
    r.allow_only({"dt", "start", "duration", "with_landmarks", "robot_to_robot", "robots", "initial_sigma", "gate", "ci",
                  "compensate_observer_motion", "odometry_delay_s"});
    if (r.has("dt")) o.dt = r.at("dt").number(0.0, 10.0, true);
    if (r.has("start")) o.start = r.at("start").number(0.0, kBig);
    if (r.has("duration")) o.duration = r.at("duration").number(0.0, kBig, true);
    if (r.has("with_landmarks")) o.with_landmarks = r.at("with_landmarks").boolean();
    if (r.has("robot_to_robot")) o.robot_to_robot = r.at("robot_to_robot").boolean();
    if (r.has("compensate_observer_motion")) o.compensate_observer_motion = r.at("compensate_observer_motion").boolean();
    if (r.has("odometry_delay_s")) o.odometry_delay = r.at("odometry_delay_s").number(0.0, 5.0);
    if (r.has("robots")) {
      const Node list = r.at("robots");
      if (!list.raw().IsSequence()) list.fail("expected a list of robot ids");
      for (std::size_t i = 0; i < list.raw().size(); ++i) {
        const Node e(list.raw()[i], list.path() + "[" + std::to_string(i) + "]", &file_name, list.line());
        const double v = e.number(1.0, 1e6);
        if (v != std::floor(v)) e.fail("expected an integer robot id, got '" + e.raw().Scalar() + "'");
        o.robots.push_back(static_cast<int>(v));
      }
    }
    if (r.has("initial_sigma")) {
      const Node s = r.at("initial_sigma");
      s.allow_only({"x", "y", "heading_deg"});
      o.initial_sigma = {s.at("x").number(0.0, kBig, true), s.at("y").number(0.0, kBig, true),
                         s.at("heading_deg").number(0.0, 180.0, true) * kDeg};
    }
    if (r.has("gate")) {
      const Node g = r.at("gate");
      g.allow_only({"enabled", "probability", "recovery"});
      if (g.has("enabled")) o.gate.enabled = g.at("enabled").boolean();
      if (g.has("probability")) {
        o.gate.probability = g.at("probability").number(0.0, 1.0, true);
        if (o.gate.probability >= 1.0) g.at("probability").fail("expected a probability in (0, 1)");
      }
      if (g.has("recovery")) {
        // The rule that keeps the gate from locking a robot out (estimation/common.hpp, GateRecoveryOptions).
        const Node rc = g.at("recovery");
        rc.allow_only({"enabled", "after_s", "min_rejections", "position_sigma_max", "heading_sigma_max_deg"});
        auto& rec = o.gate.recovery;
        if (rc.has("enabled")) rec.enabled = rc.at("enabled").boolean();
        if (rc.has("after_s")) rec.after_s = rc.at("after_s").number(0.0, kBig, true);
        if (rc.has("min_rejections")) {
          const Node n = rc.at("min_rejections");
          const double v = n.number(1.0, 1e9);
          if (v != std::floor(v)) n.fail("expected an integer >= 1, got '" + n.raw().Scalar() + "'");
          rec.min_rejections = static_cast<int>(v);
        }
        if (rc.has("position_sigma_max")) rec.position_sigma_max = rc.at("position_sigma_max").number(0.0, kBig);
        if (rc.has("heading_sigma_max_deg")) {
          rec.heading_sigma_max = rc.at("heading_sigma_max_deg").number(0.0, 180.0) * kDeg;
        }
      }
    }
    if (r.has("ci")) {
      const Node ci = r.at("ci");
      ci.allow_only({"weight", "criterion", "relative_update"});
      if (ci.has("weight")) {
        const Node w = ci.at("weight");
        if (w.raw().IsScalar() && w.raw().Scalar() == "optimize") {
          o.ci.fixed_omega.reset();
        } else {
          const double v = w.number(0.0, 1.0, true);
          if (v >= 1.0) w.fail("expected 'optimize' or a number in (0, 1)");
          o.ci.fixed_omega = v;
        }
      }
      if (ci.has("criterion")) {
        const auto t = ci.at("criterion").text();
        if (t == "trace") o.ci.criterion = estimation::CiCriterion::Trace;
        else if (t == "determinant") o.ci.criterion = estimation::CiCriterion::Determinant;
        else ci.at("criterion").fail("expected 'trace' or 'determinant', got '" + t + "'");
      }
      if (ci.has("relative_update")) {
        const auto t = ci.at("relative_update").text();
        if (t == "per_robot") o.ci.relative_scheme = estimation::CiRelativeScheme::PerRobot;
        else if (t == "joint_bound") o.ci.relative_scheme = estimation::CiRelativeScheme::JointBound;
        else ci.at("relative_update").fail("expected 'per_robot' or 'joint_bound', got '" + t + "'");
      }
    }
  }
  o.ci.gate = o.gate;
  return c;
}

MrclamConfig load_mrclam_config(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw io::ConfigError(path, "", 0, "cannot open the config file");
  std::stringstream s;
  s << in.rdbuf();
  return parse_mrclam_config(s.str(), path);
}

}  // namespace coopnav::datasets
