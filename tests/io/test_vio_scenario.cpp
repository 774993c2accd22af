// VIO scenario YAML (io/vio_scenario.hpp): the shipped files load with Table I, and broken files give
// "<file>:<line>: <key path>: <expectation>" like the planar loader.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "coopnav/io/vio_scenario.hpp"
#include "../support/test_data.hpp"
#include "../support/test_dir.hpp"

using namespace coopnav;
namespace fs = std::filesystem;

namespace {

// A trajectory file of our own (the loader only checks that it exists), next to the YAML.
struct Dir {
  test::TestDir tmp{"vio_scenario"};
  fs::path dir = tmp.path();
  Dir() {
    fs::create_directories(dir);
    std::ofstream(dir / "traj.txt") << "0 0 0 0 0 0 0 1\n";
  }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(dir / name) << text;
    return (dir / name).string();
  }
};

const char* kBase =
    "name: t\n"                                          // 1
    "type: vio\n"                                        // 2
    "seed: 3\n"                                          // 3
    "trajectory: ./traj.txt\n"                           // 4
    "duration: 20\n"                                     // 5
    "robots:\n"                                          // 6
    "  - id: 1\n"                                        // 7
    "  - id: 2\n"                                        // 8
    "    offset: {x: 1, y: -1, z: 0.5, yaw_deg: 90}\n"   // 9
    "estimator:\n"                                       // 10
    "  clones: 11\n"                                     // 11
    "  calibration: {time_offset: false}\n"              // 12
    "initial:\n"                                         // 13
    "  sigma: {ext_theta_deg: 1.0}\n";                   // 14

std::string replace_line(const std::string& text, int line, const std::string& with) {
  std::stringstream in(text), out;
  std::string l;
  for (int i = 1; std::getline(in, l); ++i) out << (i == line ? with : l) << "\n";
  return out.str();
}

}  // namespace

TEST(VioScenario, ParsesWithDefaultsOfTableI) {
  Dir d;
  const auto s = io::load_vio_scenario(d.write("ok.yaml", kBase));
  EXPECT_EQ(s.name, "t");
  EXPECT_EQ(s.seed, 3u);
  ASSERT_EQ(s.robots.size(), 2u);
  EXPECT_EQ(fs::path(s.robots[1].trajectory), (d.dir / "traj.txt").lexically_normal());
  EXPECT_NEAR(s.robots[1].yaw, M_PI / 2, 1e-15);
  EXPECT_EQ(s.robots[1].offset, Eigen::Vector3d(1, -1, 0.5));
  EXPECT_EQ(s.clones, 11);
  EXPECT_FALSE(s.calib_time_offset);
  EXPECT_TRUE(s.calib_extrinsics);
  EXPECT_NEAR(s.sigma_ext_theta, M_PI / 180.0, 1e-15);
  // Table I defaults
  EXPECT_DOUBLE_EQ(s.cam_rate, 10.0);
  EXPECT_DOUBLE_EQ(s.imu_rate, 200.0);
  EXPECT_EQ(s.features_per_frame, 120);
  EXPECT_DOUBLE_EQ(s.gyro_white, 1.6968e-4);
  EXPECT_DOUBLE_EQ(s.gyro_walk, 1.9393e-5);
  EXPECT_DOUBLE_EQ(s.accel_white, 2.0e-3);
  EXPECT_DOUBLE_EQ(s.accel_walk, 3.0e-3);
  EXPECT_DOUBLE_EQ(s.pixel_sigma, 1.0);
  EXPECT_TRUE(s.fej);
  EXPECT_TRUE(s.zero_parallax_updates);  // ours, on by default (docs/VIO.md)
  EXPECT_EQ(s.disc_graph, "all");        // the paper's simulations: every robot linked
  EXPECT_DOUBLE_EQ(s.disc_range_m, 5.0);
  const auto ranged = io::load_vio_scenario(
      d.write("range.yaml", std::string(kBase) + "disc_vio:\n  graph: range\n  range_m: 2.5\n"));
  EXPECT_EQ(ranged.disc_graph, "range");
  EXPECT_DOUBLE_EQ(ranged.disc_range_m, 2.5);
  EXPECT_EQ(s.disc_weights, "fixed");
  EXPECT_DOUBLE_EQ(s.disc_neighbour_weight, 0.008);
  EXPECT_EQ(s.disc_schedule, "image");
  const auto ci = io::load_vio_scenario(
      d.write("ci.yaml", std::string(kBase) + "disc_vio: {weights: trace, neighbour_weight: 0.02, schedule: feature}\n"));
  EXPECT_EQ(ci.disc_weights, "trace");
  EXPECT_DOUBLE_EQ(ci.disc_neighbour_weight, 0.02);
  EXPECT_EQ(ci.disc_schedule, "feature");
  EXPECT_TRUE(io::is_vio_scenario(d.write("ok2.yaml", kBase)));
  const auto off = io::load_vio_scenario(d.write("off.yaml", replace_line(kBase, 11, "  clones: 11\n  zero_parallax_updates: false")));
  EXPECT_FALSE(off.zero_parallax_updates);
  EXPECT_THROW(io::load_vio_scenario(d.write("bad.yaml", replace_line(kBase, 11, "  clones: 11\n  zero_parallax_updates: 3"))),
               io::ConfigError);
}

TEST(VioScenario, MeasurementsIdealByDefaultRenderedWithItsOptions) {
  Dir d;
  const auto ideal = io::load_vio_scenario(d.write("i.yaml", kBase));
  EXPECT_EQ(ideal.measurements, "ideal");
  EXPECT_EQ(io::to_json(ideal)["simulation"]["measurements"], "ideal");
  EXPECT_FALSE(io::to_json(ideal)["simulation"].contains("image_noise"));
  const auto r = io::load_vio_scenario(d.write(
      "r.yaml", std::string(kBase) + "simulation: {measurements: rendered, image_noise: 3.5, patch_px: 24, max_features: 120}\n"));
  EXPECT_EQ(r.measurements, "rendered");
  EXPECT_EQ(r.image_noise, 3.5);
  EXPECT_EQ(r.patch_px, 24.0);
  EXPECT_EQ(r.max_features, 120);
  EXPECT_EQ(io::to_json(r)["simulation"]["max_features"], 120);
  const auto defaults = io::load_vio_scenario(d.write("rd.yaml", std::string(kBase) + "simulation: {measurements: rendered}\n"));
  EXPECT_EQ(defaults.image_noise, 2.0);
  EXPECT_EQ(defaults.patch_px, 20.0);
  EXPECT_EQ(defaults.max_features, 150);
}

TEST(VioScenario, ShippedScenariosAreVio) {
  const fs::path dir = fs::path(COOPNAV_SOURCE_DIR) / "configs" / "scenarios";
  EXPECT_FALSE(io::is_vio_scenario((dir / "kia_fig3.yaml").string()));
  for (const char* f : {"vio_mh05.yaml", "vio_udel_gore.yaml", "vio_tum_corridor.yaml", "vio_calibration.yaml",
                        "vio_tumvi_rooms.yaml", "vio_ci.yaml", "vio_ci_rendered.yaml", "vio_udel_gore_rendered.yaml"}) {
    EXPECT_TRUE(io::is_vio_scenario((dir / f).string())) << f;
  }
}

// The loader opens the trajectories (<data>/trajectories, tests/support/test_data.hpp).
TEST(VioScenario, ShippedScenariosLoad) {
  const fs::path traj = test::data_root() / "trajectories";
  COOPNAV_NEEDS_DATA(fs::exists(traj), "trajectory data absent: " << traj.string());
  const fs::path dir = fs::path(COOPNAV_SOURCE_DIR) / "configs" / "scenarios";
  for (const char* f : {"vio_mh05.yaml", "vio_udel_gore.yaml", "vio_tum_corridor.yaml", "vio_calibration.yaml",
                        "vio_tumvi_rooms.yaml", "vio_ci.yaml", "vio_ci_rendered.yaml", "vio_udel_gore_rendered.yaml"}) {
    EXPECT_NO_THROW(io::load_vio_scenario((dir / f).string())) << f;
  }
}

TEST(VioScenario, ErrorsNameFileLineAndKey) {
  Dir d;
  struct Case {
    int line;
    const char* with;
    const char* expect;
  };
  const Case cases[] = {
      {2, "type: planar", ":2: type: expected 'vio', got 'planar'"},
      {5, "duration: -3", ":5: duration: expected a finite number >= 0, got '-3'"},
      {4, "trajectory: ./missing.txt", ":4: trajectory: trajectory file not found"},
      {8, "  - id: 1", ":8: robots[1].id: duplicate robot id 1"},
      {9, "    offset: {x: 1, yaw: 90}", ":9: robots[1].offset.yaw: unknown key 'yaw'"},
      {11, "  clones: 1", ":11: estimator.clones: expected an integer in 2..100, got '1'"},
      {12, "  calibration: {time_offset: maybe}", ":12: estimator.calibration.time_offset: expected true or false"},
      {14, "  sigma: {ext_theta_deg: 0}", ":14: initial.sigma.ext_theta_deg: expected a finite number > 0"},
      {3, "seeds: 3", ":3: seeds: unknown key 'seeds'"},
      {1, "name: [a", "invalid YAML"},
      {3, "seed: 3\x01", ":3: column 8: "},  // a control byte (the planar scenarios' check)
      {14, "  sigma: {ext_theta_deg: 1.0}\ndisc_vio: {graph: star}",
       ":15: disc_vio.graph: expected 'all', 'ring', 'range' or 'none', got 'star'"},
      {14, "  sigma: {ext_theta_deg: 1.0}\ndisc_vio: {graph: range, range_m: 0}",
       ":15: disc_vio.range_m: expected a finite number > 0, got '0'"},
      {14, "  sigma: {ext_theta_deg: 1.0}\ndisc_vio: {graph: range, range_m: .nan}",
       ":15: disc_vio.range_m: expected a finite number, got '.nan'"},
      {14, "  sigma: {ext_theta_deg: 1.0}\ndisc_vio: {graph: range, radius: 3}", ":15: disc_vio.radius: unknown key 'radius'"},
      {14, "  sigma: {ext_theta_deg: 1.0}\ndisc_vio: {weights: optimal}",
       ":15: disc_vio.weights: expected 'fixed' or 'trace', got 'optimal'"},
      {14, "  sigma: {ext_theta_deg: 1.0}\ndisc_vio: {neighbour_weight: 0.6}",
       ":15: disc_vio.neighbour_weight: expected a weight below 0.5"},
      {14, "  sigma: {ext_theta_deg: 1.0}\ndisc_vio: {schedule: batch}",
       ":15: disc_vio.schedule: expected 'image' or 'feature', got 'batch'"},
      {14, "  sigma: {ext_theta_deg: 1.0}\nsimulation: {measurements: images}",
       ":15: simulation.measurements: expected 'ideal' or 'rendered', got 'images'"},
      {14, "  sigma: {ext_theta_deg: 1.0}\nsimulation: {image_noise: 2}",
       ":15: simulation.image_noise: applies to rendered images only: add 'measurements: rendered'"},
      {14, "  sigma: {ext_theta_deg: 1.0}\nsimulation: {measurements: ideal, max_features: 100}",
       ":15: simulation.max_features: applies to rendered images only"},
      {14, "  sigma: {ext_theta_deg: 1.0}\nsimulation: {measurements: rendered, image_noise: -1}",
       ":15: simulation.image_noise: expected a finite number >= 0, got '-1'"},
      {14, "  sigma: {ext_theta_deg: 1.0}\nsimulation: {measurements: rendered, patch_px: 4}",
       ":15: simulation.patch_px: expected a disk diameter of 8 to 200 px"},
      {14, "  sigma: {ext_theta_deg: 1.0}\nsimulation: {measurements: rendered, max_features: 5}",
       ":15: simulation.max_features: expected an integer in 8..2000, got '5'"},
      {14, "  sigma: {ext_theta_deg: 1.0}\nsimulation: {measurements: rendered, tracker: {window: 5}}",
       ":15: simulation.tracker: unknown key 'tracker'"},
  };
  for (const auto& c : cases) {
    const std::string file = d.write("bad.yaml", replace_line(kBase, c.line, c.with));
    try {
      io::load_vio_scenario(file);
      ADD_FAILURE() << "no error for line " << c.line << ": " << c.with;
    } catch (const io::ConfigError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.rfind(file, 0), 0u) << msg;
      EXPECT_NE(msg.find(c.expect), std::string::npos) << "got: " << msg << "\nexpected: " << c.expect;
    }
  }
  // missing robots: reported at the map
  try {
    io::parse_vio_scenario("name: x\ntype: vio\nseed: 1\n", "m.yaml");
    ADD_FAILURE();
  } catch (const io::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("m.yaml:1: robots: missing required key 'robots'"), std::string::npos) << e.what();
  }
}
