// The EuRoC/TUM VI (ASL layout) reader (datasets/euroc.hpp): counts of the real euroc_micro clip, its calibration
// against the published values typed into configs/datasets/euroc_cameras.yaml, the ground truth's conventions checked
// by an independent fact (the clip is stationary: the mean accelerometer reading is gravity rotated by the
// ground-truth orientation), and a table of broken files and the file:line each error must name.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "../support/test_data.hpp"
#include "../support/test_dir.hpp"
#include "coopnav/datasets/euroc.hpp"

namespace fs = std::filesystem;
using namespace coopnav;
using namespace coopnav::datasets;

namespace {

fs::path micro_root() { return coopnav::test::euroc_clip() / "mav0"; }
fs::path micro_truth() { return coopnav::test::euroc_clip_truth(); }
fs::path calib_file() { return fs::path(COOPNAV_SOURCE_DIR) / "configs" / "datasets" / "euroc_cameras.yaml"; }

#define REQUIRE_MICRO()                                                                         \
  COOPNAV_NEEDS_DATA(fs::is_directory(micro_root()) && fs::is_regular_file(micro_truth()),     \
                     "EuRoC clip " << micro_root() << " or its ground truth " << micro_truth() \
                                   << " is absent")

void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const DatasetError& e) {
    return e.what();
  }
  return "(no error)";
}

const char* kCamYaml = R"(%YAML:1.0
sensor_type: camera
T_BS:
  cols: 4
  rows: 4
  data: [1.0, 0.0, 0.0, 0.1,
         0.0, 1.0, 0.0, 0.0,
         0.0, 0.0, 1.0, 0.0,
         0.0, 0.0, 0.0, 1.0]
rate_hz: 20
resolution: [64, 48]
camera_model: pinhole
intrinsics: [40.0, 41.0, 32.0, 24.0]
distortion_model: radial-tangential
distortion_coefficients: [-0.2, 0.05, 0.001, 0.0]
)";

/// A minimal valid mav0 in `root`: cam0 with 2 images, imu0 with 3 samples, mocap ground truth (TUM VI format).
void make_sequence(const fs::path& root) {
  write(root / "cam0/data.csv", "#timestamp [ns],filename\n100,a.png\n200,b.png\n");
  write(root / "cam0/data/a.png", "x");
  write(root / "cam0/data/b.png", "x");
  write(root / "cam0/sensor.yaml", kCamYaml);
  write(root / "imu0/data.csv", "#timestamp [ns],wx,wy,wz,ax,ay,az\r\n90,0,0,0,0,0,9.8\r\n95,0,0,0,0,0,9.8\r\n"
                                "100,0.1,0.2,0.3,1,2,3\r\n");
  write(root / "mocap0/data.csv",
        "#timestamp [ns],p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z []\n"
        "100,0,0,0,1,0,0,0\n200,1,2,3,0.7071067811865476,0,0,0.7071067811865476\n");
}

}  // namespace

TEST(EurocReader, RealClipCountsRatesAndCalibration) {
  REQUIRE_MICRO();
  EurocOptions opt;
  opt.skip_missing_images = true;
  opt.ground_truth = micro_truth().string();
  const EurocSequence seq = read_euroc(micro_root().string(), opt);
  ASSERT_EQ(seq.cameras.size(), 2u);
  // The clip carries 95 stereo frames; cam1/data.csv lists 4 more rows (lines 97-100) without images.
  EXPECT_EQ(seq.cameras[0].images.size(), 95u);
  EXPECT_EQ(seq.cameras[1].images.size(), 95u);
  EXPECT_TRUE(seq.cameras[0].skipped_lines.empty());
  EXPECT_EQ(seq.cameras[1].skipped_lines, (std::vector<int>{97, 98, 99, 100}));
  for (std::size_t k = 0; k < 95; ++k) {
    EXPECT_EQ(seq.cameras[0].images[k].t_ns, seq.cameras[1].images[k].t_ns) << k;  // synchronized stereo
    if (k > 0) {
      const double dt = 1e-9 * static_cast<double>(seq.cameras[0].images[k].t_ns - seq.cameras[0].images[k - 1].t_ns);
      EXPECT_NEAR(dt, 0.05, 1e-3) << k;  // 20 Hz
    }
  }
  // IMU: 200 Hz by its median interval, strictly increasing, covering every frame.
  const auto& imu = seq.imu.samples;
  ASSERT_GT(imu.size(), 1000u);
  std::vector<std::int64_t> dts;
  for (std::size_t k = 1; k < imu.size(); ++k) {
    ASSERT_GT(imu[k].t_ns, imu[k - 1].t_ns) << k;
    dts.push_back(imu[k].t_ns - imu[k - 1].t_ns);
  }
  std::nth_element(dts.begin(), dts.begin() + static_cast<long>(dts.size() / 2), dts.end());
  EXPECT_NEAR(1e9 / static_cast<double>(dts[dts.size() / 2]), 200.0, 1.0);
  EXPECT_EQ(seq.imu.rate_hz, 200.0);
  EXPECT_LE(imu.front().t_ns, seq.cameras[0].images.front().t_ns);
  EXPECT_GE(imu.back().t_ns, seq.cameras[0].images.back().t_ns);
  EXPECT_DOUBLE_EQ(seq.imu.gyroscope_noise_density, 1.6968e-04);

  // The clip's sensor.yaml against the published calibration typed into the coopnav file.
  for (const auto& cam : seq.cameras) {
    const EurocCameraCalib ref = read_camera_calibration_file(calib_file().string(), cam.name);
    EXPECT_EQ(cam.calib.width, 752);
    EXPECT_EQ(cam.calib.height, 480);
    EXPECT_EQ(cam.calib.model, vio::DistortionModel::kRadTan);
    EXPECT_LT((cam.calib.zeta - ref.zeta).cwiseAbs().maxCoeff(), 1e-12) << cam.name;
    EXPECT_LT((cam.calib.T_B_C - ref.T_B_C).cwiseAbs().maxCoeff(), 1e-12) << cam.name;
  }
  // Stereo baseline of the VI-Sensor: 11.0 cm.
  const Eigen::Vector3d b = seq.cameras[1].calib.T_B_C.block<3, 1>(0, 3) - seq.cameras[0].calib.T_B_C.block<3, 1>(0, 3);
  EXPECT_NEAR(b.norm(), 0.110, 0.002);

  // Ground truth: interpolated at every frame; the clip is stationary, so the mean specific force is gravity in the
  // body frame, R_W_B^T [0 0 g] (Hamilton q_W_B, w first), up to the accelerometer bias (< 0.1 m/s^2 here).
  ASSERT_FALSE(seq.ground_truth.empty());
  EXPECT_TRUE(seq.ground_truth.front().has_velocity_biases);
  Eigen::Vector3d mean_a = Eigen::Vector3d::Zero();
  int n = 0;
  for (const auto& s : imu) {
    if (s.t_ns < seq.cameras[0].images.front().t_ns || s.t_ns > seq.cameras[0].images.back().t_ns) continue;
    mean_a += s.a_S;
    ++n;
  }
  mean_a /= n;
  const auto T_W_B = interpolate_pose(seq.ground_truth, seq.cameras[0].images[47].t_ns);
  ASSERT_TRUE(T_W_B.has_value());
  const Eigen::Vector3d g_B = T_W_B->linear().transpose() * Eigen::Vector3d(0, 0, 9.81);
  const double angle_deg = std::acos(std::clamp(mean_a.normalized().dot(g_B.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
  EXPECT_LT(angle_deg, 1.5);
  for (const auto& im : seq.cameras[0].images) EXPECT_TRUE(interpolate_pose(seq.ground_truth, im.t_ns).has_value());
}

TEST(EurocReader, RealClipStrictNamesTheMissingImage) {
  REQUIRE_MICRO();
  const std::string e = error_of([&] { read_euroc(micro_root().string()); });
  EXPECT_NE(e.find("cam1/data.csv:97:"), std::string::npos) << e;
  EXPECT_NE(e.find("does not exist"), std::string::npos) << e;
}

TEST(EurocReader, SyntheticSequenceTumViGroundTruthAndInterpolation) {
  test::TestDir dir("euroc_seq");
  make_sequence(dir.path() / "mav0");
  const EurocSequence seq = read_euroc(dir.path().string());  // the parent of mav0 is accepted
  ASSERT_EQ(seq.cameras.size(), 1u);
  ASSERT_EQ(seq.cameras[0].images.size(), 2u);
  EXPECT_EQ(seq.cameras[0].images[1].t_ns, 200);
  EXPECT_EQ(fs::path(seq.cameras[0].images[1].path).filename(), "b.png");
  const auto& c = seq.cameras[0].calib;
  EXPECT_EQ(c.width, 64);
  EXPECT_DOUBLE_EQ(c.zeta[1], 41.0);
  EXPECT_DOUBLE_EQ(c.zeta[6], 0.001);
  EXPECT_DOUBLE_EQ(c.T_B_C(0, 3), 0.1);
  ASSERT_EQ(seq.imu.samples.size(), 3u);  // CRLF rows
  EXPECT_DOUBLE_EQ(seq.imu.samples[2].w_S.y(), 0.2);
  EXPECT_DOUBLE_EQ(seq.imu.samples[2].a_S.z(), 3.0);
  ASSERT_EQ(seq.ground_truth.size(), 2u);
  EXPECT_FALSE(seq.ground_truth[0].has_velocity_biases);
  // Halfway: position halfway, rotation 45 deg about z.
  const auto T = interpolate_pose(seq.ground_truth, 150);
  ASSERT_TRUE(T.has_value());
  EXPECT_LT((T->translation() - Eigen::Vector3d(0.5, 1.0, 1.5)).norm(), 1e-12);
  EXPECT_LT((T->linear() - Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitZ()).toRotationMatrix()).norm(), 1e-12);
  EXPECT_FALSE(interpolate_pose(seq.ground_truth, 99).has_value());
  EXPECT_FALSE(interpolate_pose(seq.ground_truth, 150, 50).has_value());  // gap of 100 ns > 50
}

TEST(EurocReader, CalibrationFileWhenSensorYamlIsAbsent) {
  test::TestDir dir("euroc_calib");
  make_sequence(dir.path());
  fs::remove(dir.path() / "cam0/sensor.yaml");
  const std::string e = error_of([&] { read_euroc(dir.path().string()); });
  EXPECT_NE(e.find("cam0/sensor.yaml:0: missing"), std::string::npos) << e;
  EurocOptions opt;
  opt.camera_calibration = calib_file().string();
  // The file describes 752x480 cameras: the images here are dummies, only the calibration is read.
  const EurocSequence seq = read_euroc(dir.path().string(), opt);
  EXPECT_DOUBLE_EQ(seq.cameras[0].calib.zeta[0], 458.654);
  EXPECT_DOUBLE_EQ(seq.cameras[0].calib.zeta[7], 1.76187114e-05);
  EXPECT_DOUBLE_EQ(seq.cameras[0].calib.T_B_C(1, 3), -0.064676986768);
  EXPECT_NE(error_of([&] { read_camera_calibration_file(calib_file().string(), "cam7"); }).find("no camera 'cam7'"),
            std::string::npos);
}

TEST(EurocReader, BrokenFilesNameFileAndLine) {
  struct Case {
    std::string file;     ///< relative to mav0
    std::string content;  ///< replaces the file
    std::string expect;   ///< substring of the error
  };
  const std::string cam_yaml(kCamYaml);
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string s = cam_yaml;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  const std::vector<Case> cases = {
      {"cam0/data.csv", "#timestamp [ns],filename\n100,a.png\n200\n", "cam0/data.csv:3: expected 2 comma-separated fields, got 1"},
      {"cam0/data.csv", "#t,f\n200,a.png\n100,b.png\n", "cam0/data.csv:3: timestamp 100 is not after the previous row's 200"},
      {"cam0/data.csv", "#t,f\n1.5e9,a.png\n", "cam0/data.csv:2: timestamp is not a non-negative integer"},
      {"cam0/data.csv", "#t,f\n100,a.png\n200,c.png\n", "cam0/data.csv:3: image file"},
      {"imu0/data.csv", "#t,wx,wy,wz,ax,ay,az\n90,0,0,0,0,0,9.8\n95,0,0,x,0,0,9.8\n", "imu0/data.csv:3: field 4 is not a number: 'x'"},
      {"imu0/data.csv", "#t,wx,wy,wz,ax,ay,az\n90,0,0,0,0,0,nan\n", "imu0/data.csv:2: field 7 is not finite"},
      {"imu0/data.csv", "#t,wx,wy,wz,ax,ay,az\n", "imu0/data.csv:1: no IMU samples"},
      {"mocap0/data.csv", "#t,px,py,pz,qw,qx,qy,qz\n100,0,0,0,1,0,0,0\n200,0,0,0,2,0,0,0\n", "mocap0/data.csv:3: quaternion (fields 5-8) is not unit"},
      {"mocap0/data.csv", "#t,px,py,pz,qw,qx,qy,qz\n100,0,0,0,1,0,0,0,0\n", "mocap0/data.csv:2: expected 8 comma-separated fields, got 9"},
      {"cam0/sensor.yaml", replaced("intrinsics: [40.0, 41.0, 32.0, 24.0]", "intrinsics: [40.0, .nan, 32.0, 24.0]"),
       "cam0/sensor.yaml:13: 'intrinsics'[1] is not finite"},
      {"cam0/sensor.yaml", replaced("intrinsics: [40.0, 41.0, 32.0, 24.0]", "intrinsics: [40.0, 41.0, 32.0]"),
       "cam0/sensor.yaml:13: 'intrinsics' must be a list of 4 numbers"},
      {"cam0/sensor.yaml", replaced("distortion_model: radial-tangential\n", ""), "cam0/sensor.yaml:2: missing key 'distortion_model'"},
      {"cam0/sensor.yaml", replaced("radial-tangential", "omni"), "cam0/sensor.yaml:14: distortion_model 'omni' is not supported"},
      {"cam0/sensor.yaml", replaced("[1.0, 0.0, 0.0, 0.1,", "[2.0, 0.0, 0.0, 0.1,"), "cam0/sensor.yaml:6: 'T_BS' is not a rigid transform"},
      {"cam0/sensor.yaml", replaced("rate_hz: 20", "rate_hz: [20"), "cam0/sensor.yaml:"},
  };
  for (const Case& c : cases) {
    test::TestDir dir("euroc_broken");
    make_sequence(dir.path());
    write(dir.path() / c.file, c.content);
    const std::string e = error_of([&] { read_euroc(dir.path().string()); });
    EXPECT_NE(e.find(c.expect), std::string::npos) << c.file << ": expected '" << c.expect << "', got '" << e << "'";
  }
  test::TestDir dir("euroc_missing");
  make_sequence(dir.path());
  fs::remove(dir.path() / "imu0/data.csv");
  const std::string e = error_of([&] { read_euroc(dir.path().string()); });
  EXPECT_NE(e.find("imu0/data.csv:0: cannot open the file"), std::string::npos) << e;
}
