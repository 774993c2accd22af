// Images in, poses out (asl/asl_run.hpp) on the real EuRoC clip (euroc_micro: 95 stereo frames, the first 4.7 s of
// V1_01_easy, before take-off), and the errors of bad directories.
//
// The clip is a still camera: the ground truth moves 17 mm along its path (mostly the Vicon estimate's jitter) and its
// horizontal spread is 0.6 mm. What the run can show is that the filter, started at the ground truth, does not drift:
// the bound is 5 cm of position error at any image and 1 deg of orientation error over the 4.7 s. The reference is
// the same start with the images taken away (IMU only, measured here): the MSCKF must end at less than half its
// final position error, or the visual updates did nothing. The measured figures (docs/REAL_DATA.md) are 2.3 cm at
// worst and 0.95 cm at the end for the MSCKF, against 65 cm at the end for the IMU alone.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "../support/test_data.hpp"
#include "../support/test_dir.hpp"
#include "coopnav/asl/asl_run.hpp"

namespace fs = std::filesystem;
using namespace coopnav;

namespace {

fs::path micro_root() { return test::euroc_clip(); }
fs::path micro_truth() { return test::euroc_clip_truth(); }
bool have_clip() { return fs::is_directory(micro_root() / "mav0") && fs::is_regular_file(micro_truth()); }

asl::AslOptions clip_options(bool two_robots = false) {
  asl::AslOptions o;
  o.ground_truth = micro_truth().string();
  o.two_robots = two_robots;
  return o;
}

void expect_finite(const asl::AslEvaluation& e, const std::string& what) {
  for (double v : {e.ate.rmse_position_m, e.ate.rmse_orientation_deg, e.rmse_position_m, e.rmse_orientation_deg,
                   e.final_position_m, e.final_orientation_deg, e.anees_ori, e.anees_pos}) {
    EXPECT_TRUE(std::isfinite(v)) << what;
  }
  for (const auto& r : e.rpe_time) {
    EXPECT_GT(r.translation.size(), 0u) << what << " " << r.length << " s";
    for (double v : r.translation) EXPECT_TRUE(std::isfinite(v)) << what;
  }
}

/// The figures printed with every run of the test (the doc's table).
void print(const char* what, const asl::AslEvaluation& e) {
  std::printf("%-16s frames %d  ATE %.4f m %.3f deg (%s)  final %.4f m %.3f deg  max %.4f m  ANEES %.2f / %.2f  "
              "RPE 1 s %.4f m  features %.1f\n",
              what, e.frames, e.ate.rmse_position_m, e.ate.rmse_orientation_deg, e.ate.alignment.method.c_str(),
              e.final_position_m, e.final_orientation_deg, e.max_position_m, e.anees_ori, e.anees_pos,
              eval::statistics(e.rpe_time.at(0).translation).rmse, e.features_used_per_frame);
}

}  // namespace

TEST(AslRun, TheMsckfOnCam0StaysWithTheStillGroundTruth) {
  COOPNAV_NEEDS_DATA(have_clip(), "EuRoC clip " << micro_root() << " or its ground truth " << micro_truth() << " is absent");
  const auto in = asl::make_asl_input(micro_root().string(), clip_options());
  ASSERT_EQ(in.run.vio_robots.size(), 1u);
  ASSERT_EQ(in.run.frames.at(1).size(), 95u);
  EXPECT_GE(in.tracks.at(0).features_per_frame, 140.0);
  const auto run = asl::run_asl(in, "msckf");
  ASSERT_EQ(run.robots.at(1).size(), 94u);  // the first image is the initial time
  const auto ev = asl::evaluate_asl(run.robots.at(1));
  print("msckf cam0", ev);
  expect_finite(ev, "msckf");
  EXPECT_EQ(ev.ate.alignment.method, "first_pose");  // 0.6 mm of horizontal spread: no yaw to fit
  EXPECT_LT(ev.path_length_m, 0.03);
  EXPECT_TRUE(ev.rpe_distance.at(0).translation.empty());  // a still camera forms no 8 m segment
  EXPECT_LT(ev.max_position_m, 0.05);
  EXPECT_LT(ev.final_orientation_deg, 1.0);
  EXPECT_GT(ev.features_used_per_frame, 5.0);

  // The same start without the images' features: the IMU alone.
  auto imu_only = in;
  for (auto& f : imu_only.run.frames.at(1)) f.image.observations.clear();
  const auto dead = asl::evaluate_asl(asl::run_asl(imu_only, "msckf").robots.at(1));
  print("imu only", dead);
  EXPECT_LT(ev.final_position_m, 0.5 * dead.final_position_m);
}

TEST(AslRun, Cam0AndCam1AsTwoRobots) {
  COOPNAV_NEEDS_DATA(have_clip(), "EuRoC clip " << micro_root() << " or its ground truth " << micro_truth() << " is absent");
  const auto in = asl::make_asl_input(micro_root().string(), clip_options(true));
  ASSERT_EQ(in.run.vio_robots.size(), 2u);
  ASSERT_TRUE(in.cross.has_value());
  const auto& c = *in.cross;
  std::printf("cross matching: %.1f matches per pair over %d pairs, precision %.3f; %ld associations, %.3f of %ld "
              "pair observations consistent\n",
              c.matches_per_pair(), c.pairs, c.precision(), c.associations,
              static_cast<double>(c.association_consistent) / static_cast<double>(c.association_observations),
              c.association_observations);
  EXPECT_EQ(c.pairs, 95);  // cam1's 4 rows without images are past cam0's last stamp
  EXPECT_GE(c.matches_per_pair(), 20.0);
  EXPECT_GE(c.precision(), 0.95);
  EXPECT_GE(c.associations, 100);
  EXPECT_GE(static_cast<double>(c.association_consistent) / static_cast<double>(c.association_observations), 0.95);
  // Both robots' frames at the same stamps; renamed ids unique within each frame.
  ASSERT_EQ(in.frame_ns.at(1), in.frame_ns.at(2));
  for (const auto& f : in.run.frames.at(2)) {
    for (std::size_t i = 1; i < f.image.observations.size(); ++i)
      ASSERT_LT(f.image.observations[i - 1].id, f.image.observations[i].id);
  }
  for (const char* algorithm : {"cec_vio", "disc_vio"}) {
    const auto run = asl::run_asl(in, algorithm);
    for (int id : {1, 2}) {
      const auto ev = asl::evaluate_asl(run.robots.at(id));
      print((std::string(algorithm) + " robot " + std::to_string(id)).c_str(), ev);
      expect_finite(ev, algorithm);
      EXPECT_EQ(ev.frames, 94) << algorithm;
      EXPECT_LT(ev.max_position_m, 0.05) << algorithm << " robot " << id;
      EXPECT_LT(ev.final_orientation_deg, 1.0) << algorithm << " robot " << id;
    }
  }
}

namespace {

/// A small ASL directory: cam0 (3 images of noise, or what `image` writes), imu0, calibration from
/// configs/datasets/euroc_cameras.yaml, and a ground truth CSV beside mav0.
struct TinyAsl {
  explicit TinyAsl(const fs::path& root) : root(root) {
    fs::create_directories(root / "mav0" / "cam0" / "data");
    fs::create_directories(root / "mav0" / "imu0");
    std::ofstream cam(root / "mav0" / "cam0" / "data.csv"), imu(root / "mav0" / "imu0" / "data.csv"),
        gt(root / "gt.csv");
    cam << "#timestamp [ns],filename\n";
    imu << "#timestamp [ns],w_RS_S_x,w_RS_S_y,w_RS_S_z,a_RS_S_x,a_RS_S_y,a_RS_S_z\n";
    gt << "#time(ns),px,py,pz,qw,qx,qy,qz,vx,vy,vz,bwx,bwy,bwz,bax,bay,baz\n";
    cv::Mat noise(480, 752, CV_8UC1);
    cv::randu(noise, 0, 255);
    for (int k = 0; k < 3; ++k) {
      const long t = 1'000'000'000L + 50'000'000L * k;
      cam << t << "," << t << ".png\n";
      cv::imwrite((root / "mav0" / "cam0" / "data" / (std::to_string(t) + ".png")).string(), noise);
    }
    for (int k = 0; k <= 40; ++k) {
      const long t = 1'000'000'000L + 5'000'000L * k;
      imu << t << ",0,0,0,0,0,9.81\n";
      gt << t << ",0,0,1,1,0,0,0,0,0,0,0,0,0,0,0,0\n";
    }
  }
  asl::AslOptions options() const {
    asl::AslOptions o;
    o.camera_calibration = std::string(COOPNAV_SOURCE_DIR) + "/configs/datasets/euroc_cameras.yaml";
    o.ground_truth = (root / "gt.csv").string();
    return o;
  }
  fs::path image(int k) const { return root / "mav0" / "cam0" / "data" / (std::to_string(1'000'000'000L + 50'000'000L * k) + ".png"); }
  fs::path root;
};

/// The message of the DatasetError `f` throws (empty if it throws nothing or something else).
template <class F>
std::string dataset_error(F f) {
  try {
    f();
  } catch (const datasets::DatasetError& e) {
    return e.what();
  } catch (...) {
    return "(another exception)";
  }
  return "(no exception)";
}

}  // namespace

TEST(AslRun, ATinyDirectoryRunsAndBadOnesAreRefusedNamingTheFile) {
  test::TestDir dir("asl");
  const TinyAsl asl(dir.path());
  EXPECT_TRUE(asl::is_asl_dataset(dir.path().string()));
  EXPECT_TRUE(asl::is_asl_dataset((dir.path() / "mav0").string()));
  EXPECT_FALSE(asl::is_asl_dataset((dir.path() / "mav0" / "cam0").string()));
  {
    const auto in = asl::make_asl_input(dir.path().string(), asl.options());
    EXPECT_EQ(in.run.frames.at(1).size(), 3u);
    const auto run = asl::run_asl(in, "msckf");
    EXPECT_EQ(run.robots.at(1).size(), 2u);
    EXPECT_THROW(asl::run_asl(in, "disc_vio"), std::invalid_argument);  // one robot
  }
  // No ground truth: neither in mav0 nor given.
  auto o = asl.options();
  o.ground_truth.reset();
  EXPECT_NE(dataset_error([&] { asl::make_asl_input(dir.path().string(), o); }).find("no ground truth"), std::string::npos);
  // Two robots without cam1.
  o = asl.options();
  o.two_robots = true;
  EXPECT_NE(dataset_error([&] { asl::make_asl_input(dir.path().string(), o); }).find("cam1"), std::string::npos);
  // A window without two images.
  o = asl.options();
  o.start_s = 10.0;
  EXPECT_NE(dataset_error([&] { asl::make_asl_input(dir.path().string(), o); }).find("fewer than 2 images"), std::string::npos);
  // A first image outside the ground truth.
  o = asl.options();
  {
    std::ofstream gt(dir.path() / "late_gt.csv");
    gt << "#time(ns),px,py,pz,qw,qx,qy,qz\n2000000000,0,0,1,1,0,0,0\n2005000000,0,0,1,1,0,0,0\n";
  }
  o.ground_truth = (dir.path() / "late_gt.csv").string();
  const auto late = dataset_error([&] { asl::make_asl_input(dir.path().string(), o); });
  EXPECT_NE(late.find("late_gt.csv"), std::string::npos) << late;
  EXPECT_NE(late.find("no ground truth at t = 1000000000"), std::string::npos) << late;
  // An image that is not an image.
  { std::ofstream(asl.image(1)) << "not a png"; }
  const auto bad = dataset_error([&] { asl::make_asl_input(dir.path().string(), asl.options()); });
  EXPECT_NE(bad.find(asl.image(1).filename().string()), std::string::npos) << bad;
  EXPECT_NE(bad.find("cannot read the image (data.csv line 3)"), std::string::npos) << bad;
  // An image file that is absent: the row is skipped (a clip cut from a sequence), the run goes on.
  fs::remove(asl.image(1));
  const auto in = asl::make_asl_input(dir.path().string(), asl.options());
  EXPECT_EQ(in.run.frames.at(1).size(), 2u);
  EXPECT_EQ(in.sequence.cameras.at(0).skipped_lines, std::vector<int>{3});
}
