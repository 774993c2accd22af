// VIO scenario YAML loader (schema: configs/scenarios/README.md, "VIO scenarios"). Values are read through
// detail::Field, so errors read like the planar loader's: <file>:<line>: <key path>: <what was expected>.
#include "coopnav/io/vio_scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <cstdlib>
#include <filesystem>
#include <set>

#include "coopnav/io/yaml_errors.hpp"
#include "yaml_field.hpp"

namespace coopnav::io {

namespace {

using detail::Field;
namespace fs = std::filesystem;
constexpr double kDeg2Rad = 3.14159265358979323846 / 180.0;

class VioParser {
public:
  VioParser(const YAML::Node& root, std::string file, std::string base_dir)
      : file_(std::move(file)), base_(std::move(base_dir)), root_(root, "", file_, 1) {}

  VioScenario parse() {
    if (!root_.is_map()) root_.fail("expected the scenario to be a map with keys name, type, seed, trajectory, robots, ...");
    root_.allow_keys({"name", "type", "seed", "trajectory", "start", "duration", "robots", "simulation", "imu_noise",
                      "estimator", "initial", "disc_vio", "metrics"});
    root_.req("type").one_of({"vio"});
    s_.source_file = file_;
    s_.name = root_.req("name").str();
    s_.seed = static_cast<std::uint64_t>(root_.req("seed").integer_at_least(0));
    std::string default_traj;
    if (auto f = root_.opt("trajectory")) default_traj = trajectory(*f);
    if (auto f = root_.opt("start")) s_.start = f->non_negative();
    if (auto f = root_.opt("duration")) s_.duration = f->non_negative();
    robots(default_traj);
    if (auto f = root_.opt("simulation")) simulation(*f);
    if (auto f = root_.opt("imu_noise")) {
      f->allow_keys({"gyro_white", "gyro_walk", "accel_white", "accel_walk"});
      if (auto g = f->opt("gyro_white")) s_.gyro_white = g->non_negative();
      if (auto g = f->opt("gyro_walk")) s_.gyro_walk = g->non_negative();
      if (auto g = f->opt("accel_white")) s_.accel_white = g->non_negative();
      if (auto g = f->opt("accel_walk")) s_.accel_walk = g->non_negative();
    }
    if (auto f = root_.opt("estimator")) estimator(*f);
    if (auto f = root_.opt("initial")) initial(*f);
    if (auto f = root_.opt("disc_vio")) {
      f->allow_keys({"graph", "range_m", "weights", "neighbour_weight", "schedule"});
      if (auto g = f->opt("graph")) s_.disc_graph = g->one_of({"all", "ring", "range", "none"});  // vio/comm_graph.hpp
      if (auto g = f->opt("range_m")) s_.disc_range_m = g->positive();
      if (auto g = f->opt("weights")) s_.disc_weights = g->one_of({"fixed", "trace"});  // vio/disc_vio.hpp
      if (auto g = f->opt("neighbour_weight")) {
        s_.disc_neighbour_weight = g->positive();
        if (!(s_.disc_neighbour_weight < 0.5)) g->fail("expected a weight below 0.5 (ω_i = 1 − L ω_j must stay positive)");
      }
      if (auto g = f->opt("schedule")) s_.disc_schedule = g->one_of({"image", "feature"});
    }
    if (auto f = root_.opt("metrics")) {
      f->allow_keys({"rpe_segments"});
      if (auto g = f->opt("rpe_segments")) {
        s_.rpe_segments.clear();
        for (const auto& e : g->seq()) s_.rpe_segments.push_back(e.positive());
        if (s_.rpe_segments.empty()) g->fail("expected at least one segment length (m)");
      }
    }
    return s_;
  }

private:
  /// A bare name (no '/') is <data dir>/trajectories/<name>.txt, the data dir being $COOPNAV_DATA_DIR, else
  /// <YAML file's directory>/../../../shared/data: for configs/scenarios/ the default data directory
  /// (docs/conventions.md, "Data"). A path is relative to the YAML file.
  std::string trajectory(const Field& f) const {
    const std::string v = f.str();
    fs::path p;
    if (v.find('/') == std::string::npos) {
      const char* env = std::getenv("COOPNAV_DATA_DIR");
      const fs::path data = env && *env ? fs::path(env) : fs::path(base_) / ".." / ".." / ".." / "shared" / "data";
      p = data / "trajectories" / (v + ".txt");
    } else {
      p = fs::path(v).is_absolute() ? fs::path(v) : fs::path(base_) / v;
    }
    p = p.lexically_normal();
    if (!fs::is_regular_file(p)) f.fail("trajectory file not found: " + p.string() + " (set COOPNAV_DATA_DIR?)");
    return p.string();
  }

  void robots(const std::string& default_traj) {
    const Field list = root_.req("robots");
    std::set<int> ids;
    for (const auto& r : list.seq()) {
      r.allow_keys({"id", "trajectory", "offset"});
      VioRobotConfig rc;
      const Field idf = r.req("id");
      rc.id = idf.robot_id();
      if (!ids.insert(rc.id).second) idf.fail("duplicate robot id " + std::to_string(rc.id));
      if (auto t = r.opt("trajectory")) {
        rc.trajectory = trajectory(*t);
      } else if (default_traj.empty()) {
        r.fail_at("trajectory", "missing 'trajectory' (give it here or at the top level)");
      } else {
        rc.trajectory = default_traj;
      }
      if (auto o = r.opt("offset")) {
        o->allow_keys({"x", "y", "z", "yaw_deg"});
        if (auto g = o->opt("x")) rc.offset.x() = g->number();
        if (auto g = o->opt("y")) rc.offset.y() = g->number();
        if (auto g = o->opt("z")) rc.offset.z() = g->number();
        if (auto g = o->opt("yaw_deg")) rc.yaw = g->number() * kDeg2Rad;
      }
      s_.robots.push_back(rc);
    }
    if (s_.robots.empty()) list.fail("expected at least one robot");
    std::sort(s_.robots.begin(), s_.robots.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
  }

  void simulation(const Field& f) {
    f.allow_keys({"cam_rate", "imu_rate", "features_per_frame", "pixel_sigma", "min_depth", "max_depth", "knot_dt",
                  "start_distance", "distortion", "measurements", "image_noise", "patch_px", "max_features"});
    if (auto g = f.opt("cam_rate")) s_.cam_rate = g->positive();
    if (auto g = f.opt("imu_rate")) s_.imu_rate = g->positive();
    if (auto g = f.opt("features_per_frame")) s_.features_per_frame = static_cast<int>(g->integer_in(1, 10000));
    if (auto g = f.opt("pixel_sigma")) s_.pixel_sigma = g->non_negative();
    if (auto g = f.opt("min_depth")) s_.min_depth = g->positive();
    if (auto g = f.opt("max_depth")) s_.max_depth = g->positive();
    if (s_.max_depth <= s_.min_depth) f.fail_at("max_depth", "expected max_depth > min_depth");
    if (auto g = f.opt("knot_dt")) s_.knot_dt = g->positive();
    if (auto g = f.opt("start_distance")) s_.start_distance = g->non_negative();
    if (auto g = f.opt("distortion")) s_.distortion = g->one_of({"radtan", "equidistant"});
    if (s_.imu_rate < s_.cam_rate) f.fail_at("imu_rate", "expected imu_rate >= cam_rate");
    if (auto g = f.opt("measurements")) s_.measurements = g->one_of({"ideal", "rendered"});
    for (const char* key : {"image_noise", "patch_px", "max_features"}) {
      if (f.opt(key) && s_.measurements != "rendered")
        f.fail_at(key, "applies to rendered images only: add 'measurements: rendered' (or remove it)");
    }
    if (auto g = f.opt("image_noise")) s_.image_noise = g->non_negative();
    if (auto g = f.opt("patch_px")) {
      s_.patch_px = g->positive();
      if (s_.patch_px < 8.0 || s_.patch_px > 200.0) g->fail("expected a disk diameter of 8 to 200 px");
    }
    if (auto g = f.opt("max_features")) s_.max_features = static_cast<int>(g->integer_in(8, 2000));
  }

  void estimator(const Field& f) {
    f.allow_keys({"clones", "fej", "zupt", "zero_parallax_updates", "pixel_sigma", "chi2_confidence", "calibration"});
    if (auto g = f.opt("clones")) s_.clones = static_cast<int>(g->integer_in(2, 100));
    if (auto g = f.opt("fej")) s_.fej = g->boolean();
    if (auto g = f.opt("zupt")) s_.zupt = g->boolean();
    if (auto g = f.opt("zero_parallax_updates")) s_.zero_parallax_updates = g->boolean();
    if (auto g = f.opt("pixel_sigma")) s_.estimator_pixel_sigma = g->positive();
    if (auto g = f.opt("chi2_confidence")) {
      s_.chi2_confidence = g->number();
      if (!(s_.chi2_confidence > 0.0 && s_.chi2_confidence < 1.0)) g->fail("expected a number in (0, 1)");
    }
    if (auto g = f.opt("calibration")) {
      g->allow_keys({"time_offset", "extrinsics", "intrinsics"});
      if (auto h = g->opt("time_offset")) s_.calib_time_offset = h->boolean();
      if (auto h = g->opt("extrinsics")) s_.calib_extrinsics = h->boolean();
      if (auto h = g->opt("intrinsics")) s_.calib_intrinsics = h->boolean();
    }
  }

  void initial(const Field& f) {
    f.allow_keys({"perturbation_scale", "sigma"});
    if (auto g = f.opt("perturbation_scale")) s_.perturbation_scale = g->non_negative();
    if (auto g = f.opt("sigma")) {
      g->allow_keys({"theta_deg", "pos", "vel", "bg", "ba", "time_offset", "ext_theta_deg", "ext_pos", "focal",
                     "center", "distortion"});
      if (auto h = g->opt("theta_deg")) s_.sigma_theta = h->positive() * kDeg2Rad;
      if (auto h = g->opt("pos")) s_.sigma_pos = h->positive();
      if (auto h = g->opt("vel")) s_.sigma_vel = h->positive();
      if (auto h = g->opt("bg")) s_.sigma_bg = h->positive();
      if (auto h = g->opt("ba")) s_.sigma_ba = h->positive();
      if (auto h = g->opt("time_offset")) s_.sigma_time_offset = h->positive();
      if (auto h = g->opt("ext_theta_deg")) s_.sigma_ext_theta = h->positive() * kDeg2Rad;
      if (auto h = g->opt("ext_pos")) s_.sigma_ext_pos = h->positive();
      if (auto h = g->opt("focal")) s_.sigma_focal = h->positive();
      if (auto h = g->opt("center")) s_.sigma_center = h->positive();
      if (auto h = g->opt("distortion")) s_.sigma_distortion = h->positive();
    }
  }

  std::string file_, base_;
  Field root_;
  VioScenario s_;
};

using detail::load_yaml;
std::string read_file(const std::string& path) { return detail::read_config_file(path, "scenario file"); }

}  // namespace

std::vector<int> VioScenario::robot_ids() const {
  std::vector<int> ids;
  for (const auto& r : robots) ids.push_back(r.id);
  return ids;
}

bool is_vio_scenario(const std::string& path) {
  const YAML::Node root = load_yaml(read_file(path), path);
  return root.IsMap() && root["type"].IsDefined() && root["type"].IsScalar() && root["type"].Scalar() == "vio";
}

VioScenario parse_vio_scenario(const std::string& yaml_text, const std::string& file_name, const std::string& base_dir) {
  check_yaml_characters(yaml_text, file_name);  // control bytes, bad UTF-8: as for the planar scenarios
  return VioParser(load_yaml(yaml_text, file_name), file_name, base_dir).parse();
}

VioScenario load_vio_scenario(const std::string& path) {
  const std::string dir = fs::absolute(fs::path(path)).parent_path().string();
  return parse_vio_scenario(read_file(path), path, dir);
}

nlohmann::json to_json(const VioScenario& s) {
  nlohmann::json j;
  j["name"] = s.name;
  j["type"] = "vio";
  j["source_file"] = s.source_file;
  j["seed"] = s.seed;
  j["start"] = s.start;
  j["duration"] = s.duration;
  for (const auto& r : s.robots) {
    j["robots"].push_back({{"id", r.id},
                           {"trajectory", r.trajectory},
                           {"offset", {r.offset.x(), r.offset.y(), r.offset.z()}},
                           {"yaw_deg", r.yaw / kDeg2Rad}});
  }
  j["simulation"] = {{"cam_rate", s.cam_rate},     {"imu_rate", s.imu_rate},   {"features_per_frame", s.features_per_frame},
                     {"pixel_sigma", s.pixel_sigma}, {"min_depth", s.min_depth}, {"max_depth", s.max_depth},
                     {"knot_dt", s.knot_dt},       {"start_distance", s.start_distance}, {"distortion", s.distortion},
                     {"measurements", s.measurements}};
  if (s.measurements == "rendered") {
    j["simulation"]["image_noise"] = s.image_noise;
    j["simulation"]["patch_px"] = s.patch_px;
    j["simulation"]["max_features"] = s.max_features;
  }
  j["imu_noise"] = {{"gyro_white", s.gyro_white}, {"gyro_walk", s.gyro_walk}, {"accel_white", s.accel_white},
                    {"accel_walk", s.accel_walk}};
  j["estimator"] = {{"clones", s.clones},
                    {"fej", s.fej},
                    {"zupt", s.zupt},
                    {"zero_parallax_updates", s.zero_parallax_updates},
                    {"pixel_sigma", s.estimator_pixel_sigma},
                    {"chi2_confidence", s.chi2_confidence},
                    {"calibration",
                     {{"time_offset", s.calib_time_offset}, {"extrinsics", s.calib_extrinsics}, {"intrinsics", s.calib_intrinsics}}}};
  j["initial"] = {{"perturbation_scale", s.perturbation_scale},
                  {"sigma",
                   {{"theta_deg", s.sigma_theta / kDeg2Rad}, {"pos", s.sigma_pos}, {"vel", s.sigma_vel},
                    {"bg", s.sigma_bg}, {"ba", s.sigma_ba}, {"time_offset", s.sigma_time_offset},
                    {"ext_theta_deg", s.sigma_ext_theta / kDeg2Rad}, {"ext_pos", s.sigma_ext_pos},
                    {"focal", s.sigma_focal}, {"center", s.sigma_center}, {"distortion", s.sigma_distortion}}}};
  j["disc_vio"] = {{"graph", s.disc_graph},
                   {"range_m", s.disc_range_m},
                   {"weights", s.disc_weights},
                   {"neighbour_weight", s.disc_neighbour_weight},
                   {"schedule", s.disc_schedule}};
  j["metrics"] = {{"rpe_segments", s.rpe_segments}};
  return j;
}

}  // namespace coopnav::io
