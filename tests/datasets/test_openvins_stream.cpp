// The reader of recorded OpenVINS streams (datasets/openvins_stream.hpp): counts of the real udel_gore_s0 against
// its README, the frame conventions checked by independent facts (the recorded gyro and accelerometer integrate to
// the next frame's true orientation and velocity; coopnav's camera model maps the true poses onto the recorded
// pixels and undistorts them onto the recorded normalized coordinates), and a table of broken files and the
// message each must produce.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <string>

#include "../support/test_data.hpp"
#include "../support/test_dir.hpp"
#include "coopnav/datasets/openvins_stream.hpp"
#include "coopnav/vio/camera_model.hpp"
#include "coopnav/vio/feature.hpp"

namespace fs = std::filesystem;
using namespace coopnav;
using namespace coopnav::datasets;

namespace {

fs::path stream_dir(const std::string& name) { return coopnav::test::data_root() / "openvins_streams" / name; }

/// udel_gore_s0, read once; null if absent.
const OpenVinsStream* udel_s0() {
  static const std::unique_ptr<OpenVinsStream> s = [] {
    const fs::path d = stream_dir("udel_gore_s0");
    return is_openvins_stream(d.string()) ? std::make_unique<OpenVinsStream>(read_openvins_stream(d.string())) : nullptr;
  }();
  return s.get();
}

#define REQUIRE_UDEL_S0(var)                \
  const OpenVinsStream* var = udel_s0();    \
  COOPNAV_NEEDS_DATA(var, "OpenVINS stream udel_gore_s0 not found at " << stream_dir("udel_gore_s0").string())

TEST(OpenVinsStreamReal, CountsAndCalibrationAsTheReadme) {
  REQUIRE_UDEL_S0(s);
  EXPECT_EQ(s->name, "udel_gore_s0");
  EXPECT_EQ(s->frames.size(), 1702u);  // README table
  EXPECT_EQ(s->truth.size(), 1702u);
  EXPECT_EQ(s->openvins.size(), 1702u);
  EXPECT_EQ(s->imu.size(), 34079u);  // timing.txt: imu 34079
  ASSERT_TRUE(s->timing.has_value());
  EXPECT_EQ(s->timing->frames, 1702);
  EXPECT_EQ(s->timing->imu_samples, 34079);
  EXPECT_EQ(s->observation_count(), 204225u);  // features.csv: 204226 lines with the header
  std::size_t most = 0;
  for (const auto& f : s->frames) {
    most = std::max(most, f.observations.size());
    EXPECT_EQ(f.cam, 0);  // monocular
  }
  EXPECT_LE(most, 120u);  // num_pts
  EXPECT_EQ(s->calibration.max_features_per_frame, 120);
  // Frames at 10 Hz, IMU at 200 Hz, the filter started at the first IMU sample.
  EXPECT_NEAR((s->frames.back().t_cam - s->frames.front().t_cam) / 1701.0, 0.1, 1e-6);
  EXPECT_NEAR((s->imu.back().t - s->imu.front().t) / 34078.0, 0.005, 1e-6);
  EXPECT_EQ(s->initial.t, s->imu.front().t);
  // camera.yaml
  ASSERT_EQ(s->calibration.cams.size(), 1u);
  const auto& c = s->calibration.cams[0];
  EXPECT_EQ(c.width, 752);
  EXPECT_EQ(c.height, 480);
  EXPECT_DOUBLE_EQ(c.zeta(0), 458.654);
  EXPECT_DOUBLE_EQ(c.zeta(4), -0.28340811);
  EXPECT_EQ(c.model, vio::DistortionModel::kRadTan);
  EXPECT_DOUBLE_EQ(c.t_offset, 0.0);
  EXPECT_NEAR(c.p_C_I(0), 0.065222909535508, 1e-15);
  EXPECT_DOUBLE_EQ(s->calibration.pixel_sigma, 1.0);
  EXPECT_DOUBLE_EQ(s->calibration.imu_noise.sigma_g, 1.6968e-04);
  EXPECT_DOUBLE_EQ(s->calibration.imu_noise.sigma_wa, 3.0e-03);
  EXPECT_DOUBLE_EQ(s->calibration.imu_noise.gravity, 9.81);
  // initial_state.csv: the README's prior, [theta p v bg ba]
  for (int k = 0; k < 3; ++k) {
    EXPECT_DOUBLE_EQ(s->initial_variance(k), 0.017 * 0.017);
    EXPECT_DOUBLE_EQ(s->initial_variance(3 + k), 0.05 * 0.05);
    EXPECT_DOUBLE_EQ(s->initial_variance(6 + k), 0.01 * 0.01);
    EXPECT_DOUBLE_EQ(s->initial_variance(9 + k), 0.02 * 0.02);
    EXPECT_DOUBLE_EQ(s->initial_variance(12 + k), 0.02 * 0.02);
  }
  EXPECT_TRUE(s->openvins.back().updated);
}

// The orientation columns are JPL q_GtoI (coopnav's q_I_G): integrating the recorded gyro (minus the true bias) with
// coopnav's propagation R_I_G(t + dt) = Exp(-w dt) R_I_G(t) from one frame's truth lands on the next frame's truth
// within the gyro noise. Read as the other convention (R_G_I), the same integration misses by about |w| dt. And
// the specific force a = R_I_G (a_G - g_G), g_G = [0 0 -9.81]: integrating R_G_I (a_m - b_a) + g_G gives the true
// velocity change; with the gravity sign flipped it would miss by 2 g dt = 2 m/s per frame.
TEST(OpenVinsStreamReal, RecordedImuIntegratesToTheTruthOfTheNextFrame) {
  REQUIRE_UDEL_S0(s);
  const auto& imu = s->imu;
  // Camera stamps are not on IMU samples (the simulator's two clocks drift apart by up to a sample): the
  // measurements are interpolated linearly at the frame times.
  const auto at = [&](std::size_t j, double t) {
    const double f = (t - imu[j].t) / (imu[j + 1].t - imu[j].t);
    vio::ImuSample m;
    m.t = t;
    m.w_m = (1 - f) * imu[j].w_m + f * imu[j + 1].w_m;
    m.a_m = (1 - f) * imu[j].a_m + f * imu[j + 1].a_m;
    return m;
  };
  std::size_t i = 0;
  double worst_jpl = 0, sum_flipped = 0, worst_dv = 0;
  int n = 0;
  for (std::size_t k = 0; k + 1 < s->truth.size(); k += 10) {
    const auto& a = s->truth[k];
    const auto& b = s->truth[k + 1];
    while (i + 1 < imu.size() && imu[i + 1].t <= a.t) ++i;
    ASSERT_LT(i + 1, imu.size());
    ASSERT_LE(imu[i].t, a.t);
    std::vector<vio::ImuSample> pts{at(i, a.t)};
    std::size_t j = i + 1;
    for (; j < imu.size() && imu[j].t < b.t; ++j) pts.push_back(imu[j]);
    ASSERT_LT(j, imu.size());
    pts.push_back(at(j - 1, b.t));
    Eigen::Matrix3d R = a.imu.R_I_G();                   // JPL reading
    Eigen::Matrix3d R_flip = a.imu.R_I_G().transpose();  // the same numbers read as the other convention
    Eigen::Vector3d v = a.imu.v_G_I;
    for (std::size_t m = 0; m + 1 < pts.size(); ++m) {
      const double dt = pts[m + 1].t - pts[m].t;
      const Eigen::Vector3d w = 0.5 * (pts[m].w_m + pts[m + 1].w_m) - a.imu.b_g;
      const Eigen::Vector3d f = 0.5 * (pts[m].a_m + pts[m + 1].a_m) - a.imu.b_a;
      const Eigen::Matrix3d R_mid = vio::exp_so3(-0.5 * w * dt) * R;
      v += (R_mid.transpose() * f + Eigen::Vector3d(0, 0, -9.81)) * dt;
      R = vio::exp_so3(-w * dt) * R;
      R_flip = vio::exp_so3(-w * dt) * R_flip;
    }
    worst_jpl = std::max(worst_jpl, vio::log_so3(R * b.imu.R_I_G().transpose()).norm());
    sum_flipped += vio::log_so3(R_flip * b.imu.R_I_G()).norm();  // against b read the same way
    worst_dv = std::max(worst_dv, (v - b.imu.v_G_I).norm());
    ++n;
  }
  std::printf("%d frame pairs: worst orientation miss %.3g rad (flipped: mean %.3g rad), worst velocity miss %.3g m/s\n",
              n, worst_jpl, sum_flipped / n, worst_dv);
  ASSERT_GT(n, 100);
  // Gyro noise over 0.1 s: 1.7e-4 rad/sqrt(s) * sqrt(0.1) = 5e-5 rad; the trapezoid rule's error is below that.
  EXPECT_LT(worst_jpl, 5e-4) << "rad";
  EXPECT_GT(sum_flipped / n, 20 * worst_jpl) << "the flipped convention should not fit";
  // Accelerometer noise 2e-3 m/s^2/sqrt(Hz) over 0.1 s: ~6e-4 m/s; the midpoint rule adds a few mm/s at most.
  EXPECT_LT(worst_dv, 0.02) << "m/s";
}

// camera.yaml's extrinsics (q_ItoC JPL = coopnav's q_C_I, p_IinC = coopnav's p_C_I), intrinsics and radtan model are
// the ones that made the pixels: features triangulated from the TRUE poses reproject through coopnav's project()
// onto the recorded u,v with the 1 px noise; and coopnav's undistort() of u,v gives the recorded un,vn (up to
// OpenCV's unconverged iterations at the corners).
TEST(OpenVinsStreamReal, CoopnavCameraModelMapsTheTruthOntoTheRecordedPixels) {
  REQUIRE_UDEL_S0(s);
  const auto& cam = s->calibration.cams[0];
  std::vector<double> norm_diff, px_diff;
  for (std::size_t k = 0; k < 200; ++k) {
    for (const auto& o : s->frames[k].observations) {
      norm_diff.push_back((vio::undistort(cam.model, cam.zeta, o.uv) - o.uv_norm).norm());
      px_diff.push_back((vio::distort(cam.model, cam.zeta, o.uv_norm) - o.uv).norm());
    }
  }
  std::sort(norm_diff.begin(), norm_diff.end());
  std::sort(px_diff.begin(), px_diff.end());
  const auto q = [](const std::vector<double>& v, double f) { return v[static_cast<std::size_t>(f * (v.size() - 1))]; };
  // coopnav's undistort() is the exact inverse of its distort(); OpenCV's undistortPoints (which made un,vn) stops
  // after 5 fixed-point iterations, short of convergence at the image corners (k1 = -0.28): most points agree to
  // 1e-5, the corners are off by up to ~0.3 px. OpenVINS triangulates with un,vn, coopnav with its own.
  EXPECT_LT(q(norm_diff, 0.5), 1e-4);
  EXPECT_LT(px_diff.back(), 0.5) << "px";
  std::printf("undistort vs (un,vn): median %.3g, 99%% %.3g, max %.3g; distort(un,vn) vs (u,v): median %.3g px, 99%% %.3g px, max %.3g px\n",
              q(norm_diff, 0.5), q(norm_diff, 0.99), norm_diff.back(), q(px_diff, 0.5), q(px_diff, 0.99), px_diff.back());

  // Tracks of the first 60 frames, triangulated in a state whose clones are the true poses.
  const std::size_t K = 60;
  vio::State state(s->truth[0].t, s->truth[0].imu, s->calibration.cams, {vio::CameraOptions{false, false, false}});
  std::map<std::uint64_t, vio::FeatureTrack> tracks;
  for (std::size_t k = 0; k < K; ++k) {
    vio::Clone c;
    c.t_cam = s->frames[k].t_cam;
    c.q_I_G = c.q_I_G_fej = s->truth[k].imu.q_I_G;
    c.p_G_I = c.p_G_I_fej = s->truth[k].imu.p_G_I;
    state.clones.push_back(c);
    for (const auto& o : s->frames[k].observations) {
      auto& t = tracks[o.id];
      t.id = o.id;
      t.obs.push_back({s->frames[k].t_cam, 0, o.uv});
    }
  }
  double sum2 = 0;
  long rows = 0, used = 0;
  for (const auto& [id, t] : tracks) {
    if (t.obs.size() < 8) continue;
    const auto p_f = vio::triangulate(state, t);
    if (!p_f) continue;
    ++used;
    for (const auto& o : t.obs) {
      const auto& c = state.clones[static_cast<std::size_t>(state.find_clone(o.t_cam))];
      const Eigen::Vector2d z = vio::project(c.q_I_G, c.p_G_I, cam.q_C_I, cam.p_C_I, cam.model, cam.zeta, *p_f);
      sum2 += (z - o.uv).squaredNorm();
      rows += 2;
    }
  }
  ASSERT_GT(used, 200);
  const double rms = std::sqrt(sum2 / static_cast<double>(rows));
  std::printf("%ld tracks from the true poses: reprojection RMS %.3f px\n", used, rms);
  // 1 px noise per axis, less the 3 dof of each fitted feature (>= 8 observations: a factor >= sqrt(13/16)).
  EXPECT_GT(rms, 0.8);
  EXPECT_LT(rms, 1.1);
}

// ---- malformed input ----

const char* kCamera = R"(cam0:
  resolution: [752, 480]
  intrinsics: [458.654, 457.296, 367.215, 248.375]
  distortion_model: radtan
  distortion_coeffs: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]
  q_ItoC_jpl_xyzw: [0, 0, 0, 1]
  R_ItoC:
    - [1, 0, 0]
    - [0, 1, 0]
    - [0, 0, 1]
  p_IinC: [0.1, 0.0, 0.0]
time_offset_cam_imu: 0.0
pixel_noise_sigma: 1.0
imu:
  rate_hz: 200
  gyroscope_noise_density: 1.6968e-04
  gyroscope_random_walk: 1.9393e-05
  accelerometer_noise_density: 2.0e-03
  accelerometer_random_walk: 3.0e-03
camera_rate_hz: 10
gravity_mag: 9.81
)";

const std::string kState = "0,0,0,1,1,2,3,0,0,0,0,0,0,0,0,0";  // q p v bg ba after t

std::map<std::string, std::string> valid_files() {
  return {
      {"camera.yaml", kCamera},
      {"imu.csv", "t,wx,wy,wz,ax,ay,az\n10.0,0,0,0,0,0,9.81\n10.005,0,0,0,0,0,9.81\n10.01,0,0,0,0,0,9.81\n"},
      {"features.csv", "t,cam,id,u,v,un,vn\n10.005,0,7,300,200,-0.1,-0.1\n10.005,0,8,310,210,-0.08,-0.08\n"
                       "10.01,0,7,301,201,-0.1,-0.1\n"},
      {"groundtruth.csv", "t,qx,qy,qz,qw,px,py,pz,vx,vy,vz,bgx,bgy,bgz,bax,bay,baz\n10.005," + kState + "\n10.01," +
                              kState + "\n"},
      {"initial_state.csv",
       "t,qx,qy,qz,qw,px,py,pz,vx,vy,vz,bgx,bgy,bgz,bax,bay,baz,Pth_x,Pth_y,Pth_z,Pp_x,Pp_y,Pp_z,Pv_x,Pv_y,Pv_z,"
       "Pbg_x,Pbg_y,Pbg_z,Pba_x,Pba_y,Pba_z\n10.0," +
           kState + ",1,1,1,1,1,1,1,1,1,1,1,1,1,1,1\n"},
  };
}

fs::path temp_root() {
  static const fs::path root = coopnav::test::make_temp_dir("openvins_stream_reader");
  return root;
}

class TempCleanup : public ::testing::Environment {
public:
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(temp_root(), ec);
  }
};
[[maybe_unused]] const auto* const kCleanup = ::testing::AddGlobalTestEnvironment(new TempCleanup);

fs::path write_stream(const std::string& name, const std::map<std::string, std::string>& files) {
  const fs::path dir = temp_root() / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (const auto& [file, text] : files) std::ofstream(dir / file, std::ios::binary) << text;
  return dir;
}

/// Replaces the first occurrence of `from` in file `file` of the valid stream.
std::map<std::string, std::string> with(const std::string& file, const std::string& from, const std::string& to) {
  auto f = valid_files();
  const auto at = f.at(file).find(from);
  if (at == std::string::npos) throw std::logic_error("test: '" + from + "' not in " + file);
  f[file].replace(at, from.size(), to);
  return f;
}

TEST(OpenVinsStreamReader, ReadsAValidStream) {
  const auto dir = write_stream("valid", valid_files());
  ASSERT_TRUE(is_openvins_stream(dir.string()));
  const auto s = read_openvins_stream(dir.string());
  ASSERT_EQ(s.frames.size(), 2u);
  EXPECT_EQ(s.frames[0].observations.size(), 2u);
  EXPECT_EQ(s.frames[1].observations[0].id, 7u);
  EXPECT_EQ(s.frames[1].observations[0].uv, Eigen::Vector2d(301, 201));
  EXPECT_EQ(s.imu.size(), 3u);
  EXPECT_EQ(s.initial.imu.p_G_I, Eigen::Vector3d(1, 2, 3));
  EXPECT_TRUE(s.openvins.empty());  // optional files
  EXPECT_FALSE(s.timing.has_value());
  const auto frame = s.camera_frame(0);
  EXPECT_EQ(frame.observations.size(), 2u);
  EXPECT_EQ(frame.observations[1].uv, Eigen::Vector2d(310, 210));
}

TEST(OpenVinsStreamReader, AFrameWithoutObservationsIsStillAFrame) {
  auto f = valid_files();
  f["features.csv"] = "t,cam,id,u,v,un,vn\n10.01,0,7,301,201,-0.1,-0.1\n";
  const auto s = read_openvins_stream(write_stream("empty_frame", f).string());
  ASSERT_EQ(s.frames.size(), 2u);
  EXPECT_TRUE(s.frames[0].observations.empty());
  EXPECT_EQ(s.frames[1].observations.size(), 1u);
}

TEST(OpenVinsStreamReader, ToleratesCrlfBlankLinesAndReorderedColumns) {
  auto f = valid_files();
  f["imu.csv"] = "t,ax,ay,az,wx,wy,wz,extra\r\n10.0,0,0,9.81,0.1,0,0,x\r\n\r\n10.005,0,0,9.81,0,0,0,y\r\n";
  const auto s = read_openvins_stream(write_stream("crlf", f).string());
  ASSERT_EQ(s.imu.size(), 2u);
  EXPECT_DOUBLE_EQ(s.imu[0].w_m(0), 0.1);
  EXPECT_DOUBLE_EQ(s.imu[0].a_m(2), 9.81);
}

TEST(OpenVinsStreamReader, IsNotAnMrclamDirectory) {
  auto f = valid_files();
  f.erase("features.csv");
  EXPECT_FALSE(is_openvins_stream(write_stream("no_features", f).string()));
}

struct Broken {
  std::string name;
  std::map<std::string, std::string> files;
  std::vector<std::string> expected;  ///< substrings of what()
};

TEST(OpenVinsStreamReader, BrokenFilesNameFileLineAndColumn) {
  auto no_truth = valid_files();
  no_truth.erase("groundtruth.csv");
  const std::vector<Broken> cases = {
      {"missing_column", with("features.csv", ",vn\n", "\n"), {"features.csv:1:", "missing column 'vn'"}},
      {"nan", with("imu.csv", "10.005,0,0,0", "10.005,0,nan,0"), {"imu.csv:3:", "column 'wy' is not finite: 'nan'"}},
      {"not_a_number", with("imu.csv", "10.01,0,0,0,0,0,9.81", "10.01,0,0,0,0,0,9.81x"),
       {"imu.csv:4:", "column 'az' is not a number: '9.81x'"}},
      {"time_backwards", with("imu.csv", "10.01,", "10.001,"), {"imu.csv:4:", "goes backwards"}},
      {"time_repeats", with("imu.csv", "10.01,", "10.005,"), {"imu.csv:4:", "repeats", "strictly increasing"}},
      {"features_backwards", with("features.csv", "10.01,0,7", "10.0,0,7"), {"features.csv:4:", "goes backwards"}},
      {"unknown_camera", with("features.csv", "10.005,0,8", "10.005,1,8"),
       {"features.csv:3:", "column 'cam': camera 1 is not in camera.yaml"}},
      {"negative_id", with("features.csv", "10.005,0,8", "10.005,0,-8"), {"features.csv:3:", "column 'id'", "out of range"}},
      {"duplicate_id", with("features.csv", "10.005,0,8", "10.005,0,7"), {"features.csv:3:", "feature 7 twice in one frame"}},
      {"not_a_frame", with("features.csv", "10.01,0,7", "10.02,0,7"),
       {"features.csv:4:", "10.02", "is not a camera time", "groundtruth.csv"}},
      {"field_count", with("groundtruth.csv", "10.01,0,0,0,1,", "10.01,0,0,0,1,,"),
       {"groundtruth.csv:3:", "expected 17 comma-separated fields", "got 18"}},
      {"not_unit", with("groundtruth.csv", "10.01,0,0,0,1,", "10.01,0,0,0,2,"),
       {"groundtruth.csv:3:", "quaternion qx,qy,qz,qw is not unit"}},
      {"missing_file", no_truth, {"groundtruth.csv:0:", "missing"}},
      {"variance", with("initial_state.csv", ",1,1,1\n", ",1,1,0\n"),
       {"initial_state.csv:2:", "column 'Pba_z': a prior variance must be > 0"}},
      {"two_initial_rows", with("initial_state.csv", ",1,1,1\n", ",1,1,1\n10.0," + kState + ",1,1,1,1,1,1,1,1,1,1,1,1,1,1,1\n"),
       {"initial_state.csv:3:", "more than one initial state"}},
      {"initial_outside_imu", with("initial_state.csv", "\n10.0,", "\n9.0,"), {"initial_state.csv:2:", "outside the IMU"}},
      {"yaml_key", with("camera.yaml", "  p_IinC: [0.1, 0.0, 0.0]\n", ""), {"camera.yaml:", "missing key 'cam0.p_IinC'"}},
      {"yaml_list", with("camera.yaml", "[458.654, 457.296, 367.215, 248.375]", "[458.654, 457.296]"),
       {"camera.yaml:3:", "'cam0.intrinsics' must be a list of 4 numbers"}},
      {"yaml_number", with("camera.yaml", "gravity_mag: 9.81", "gravity_mag: down"), {"camera.yaml:21:", "'gravity_mag' is not a number"}},
      {"yaml_resolution", with("camera.yaml", "[752, 480]", "[1e300, 480]"),
       {"camera.yaml:2:", "resolution must be two positive integers"}},
      {"yaml_rotation", with("camera.yaml", "- [1, 0, 0]\n    - [0, 1, 0]", "- [0, 1, 0]\n    - [1, 0, 0]"),
       {"camera.yaml:", "R_ItoC is not the rotation of q_ItoC_jpl_xyzw"}},
      {"yaml_syntax", with("camera.yaml", "imu:\n", "imu: [\n"), {"camera.yaml:", "not valid YAML"}},
      {"empty_imu", with("imu.csv", "10.0,0,0,0,0,0,9.81\n10.005,0,0,0,0,0,9.81\n10.01,0,0,0,0,0,9.81\n", ""),
       {"imu.csv:1:", "no IMU samples"}},
  };
  for (const auto& c : cases) {
    const auto dir = write_stream(c.name, c.files);
    try {
      (void)read_openvins_stream(dir.string());
      ADD_FAILURE() << c.name << ": no error";
    } catch (const DatasetError& e) {
      for (const auto& x : c.expected) {
        EXPECT_NE(std::string(e.what()).find(x), std::string::npos) << c.name << ": '" << e.what() << "' lacks '" << x << "'";
      }
    } catch (const std::exception& e) {
      ADD_FAILURE() << c.name << ": not a DatasetError: " << e.what();
    }
  }
}

TEST(OpenVinsStreamReader, OptionalFilesAreCheckedWhenPresent) {
  auto f = valid_files();
  f["timing.txt"] = "frames 2 imu 3 feed_time_total_s 0.1\n";
  try {
    (void)read_openvins_stream(write_stream("timing", f).string());
    ADD_FAILURE() << "no error";
  } catch (const DatasetError& e) {
    EXPECT_NE(std::string(e.what()).find("timing.txt:1: missing key 'per_frame_ms'"), std::string::npos) << e.what();
  }
  f["timing.txt"] = "frames 2 imu 3 feed_time_total_s 0.1 per_frame_ms 50\n";
  f["openvins_estimate.csv"] = "t,qx,qy,qz,qw,px,py,pz\n10.005,0,0,0,1,0,0,0\n";
  try {
    (void)read_openvins_stream(write_stream("estimate", f).string());
    ADD_FAILURE() << "no error";
  } catch (const DatasetError& e) {
    EXPECT_NE(std::string(e.what()).find("openvins_estimate.csv:1: missing column 'Ppxx'"), std::string::npos) << e.what();
  }
}

// Bad input never crashes: seeded random edits of the valid stream (bytes replaced by characters that matter to the
// formats, bytes deleted, lines doubled) either read as a stream that keeps the header's promises or fail with a
// DatasetError; nothing else escapes.
TEST(OpenVinsStreamReader, MutatedFilesReadCleanlyOrFailWithDatasetError) {
  std::mt19937 rng(1);
  const std::string alphabet = ",\n0123456789.-+eE naNifxyz:[]#{}'\"\t\r";
  int failed = 0, read = 0;
  for (int iter = 0; iter < 400; ++iter) {
    auto files = valid_files();
    auto it = files.begin();
    std::advance(it, static_cast<long>(rng() % files.size()));
    std::string& text = it->second;
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits && !text.empty(); ++e) {
      const std::size_t at = rng() % text.size();
      switch (rng() % 3) {
        case 0: text[at] = alphabet[rng() % alphabet.size()]; break;
        case 1: text.erase(at, 1); break;
        default: {
          const std::size_t start = text.rfind('\n', at) == std::string::npos ? 0 : text.rfind('\n', at) + 1;
          const std::size_t end = text.find('\n', at);
          text.insert(start, text.substr(start, end == std::string::npos ? std::string::npos : end - start + 1));
        }
      }
    }
    const auto dir = write_stream("mutated", files);
    try {
      const auto st = read_openvins_stream(dir.string());
      ++read;
      for (std::size_t k = 1; k < st.imu.size(); ++k) ASSERT_GT(st.imu[k].t, st.imu[k - 1].t) << it->first << ":\n" << text;
      for (std::size_t k = 1; k < st.frames.size(); ++k) ASSERT_GT(st.frames[k].t_cam, st.frames[k - 1].t_cam);
      for (const auto& f : st.frames)
        for (const auto& o : f.observations) ASSERT_TRUE(o.uv.allFinite() && o.uv_norm.allFinite());
      ASSERT_NEAR(st.initial.imu.q_I_G.norm(), 1.0, 1e-12);
      ASSERT_GT(st.initial_variance.minCoeff(), 0.0);
    } catch (const DatasetError&) {
      ++failed;
    } catch (const std::exception& e) {
      ADD_FAILURE() << "not a DatasetError: " << e.what() << "\n" << it->first << ":\n" << text;
    }
  }
  EXPECT_GT(failed, 100);  // the edits do break files
  EXPECT_GT(read, 10);     // and some leave them valid (a changed digit)
}

}  // namespace
