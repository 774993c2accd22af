// The MRCLAM reader: a table of broken files and the message each must produce, tolerated formatting,
// and counts on the real dataset 6.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <unistd.h>

#include "coopnav/datasets/mrclam.hpp"
#include "mrclam_test_data.hpp"
#include "../support/test_dir.hpp"

namespace fs = std::filesystem;
using namespace coopnav::datasets;

namespace {

const std::string kHeader = "# UTIAS Multi-Robot Cooperative Localization and Mapping Dataset\n# test\n# format\n# fields\n";

/// A small valid dataset: robots 1, 2; landmark 3; barcode 99 is not in the table.
std::map<std::string, std::string> valid_files() {
  return {
      {"Barcodes.dat", kHeader + "  1 \t 5\n  2 \t 14\n  3 \t 41\n"},
      {"Landmark_Groundtruth.dat", kHeader + "  3 \t 1.0 \t 2.0 \t 0.001 \t 0.002\n"},
      {"Robot1_Odometry.dat", kHeader + "100.0 \t 0.1 \t 0.0\n100.5 \t 0.2 \t 0.1\n"},
      {"Robot1_Measurement.dat", kHeader + "100.2 \t 41 \t 1.5 \t 0.1\n100.3 \t 99 \t 2.0 \t 0.0\n"},
      {"Robot1_Groundtruth.dat", kHeader + "99.9 \t 0.0 \t 0.0 \t 0.0\n101.0 \t 0.1 \t 0.0 \t 0.0\n"},
      {"Robot2_Odometry.dat", kHeader + "100.0 \t 0.1 \t 0.0\n"},
      {"Robot2_Measurement.dat", kHeader + "100.2 \t 5 \t 1.5 \t 0.1\n"},
      {"Robot2_Groundtruth.dat", kHeader + "99.9 \t 1.0 \t 0.0 \t 3.0\n101.0 \t 1.0 \t 0.0 \t 3.0\n"},
  };
}

fs::path temp_root() {
  static const fs::path root = coopnav::test::make_temp_dir("mrclam_reader");
  return root;
}

/// Removes the temporary datasets when the program ends.
class TempCleanup : public ::testing::Environment {
public:
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(temp_root(), ec);
  }
};
[[maybe_unused]] const auto* const kCleanup = ::testing::AddGlobalTestEnvironment(new TempCleanup);

fs::path write_dataset(const std::string& name, const std::map<std::string, std::string>& files) {
  const fs::path dir = temp_root() / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (const auto& [file, text] : files) {
    std::ofstream(dir / file, std::ios::binary) << text;
  }
  return dir;
}

struct BrokenCase {
  const char* name;
  const char* file;      ///< file to replace ("" : none)
  const char* content;   ///< its new content (after the 4 header lines unless it starts with '!'); nullptr: delete
  const char* expected;  ///< what() must contain this, after the directory prefix
};

// Data lines start at line 5 (4 header comment lines).
const BrokenCase kBroken[] = {
    {"odometry_field_count", "Robot1_Odometry.dat", "100.0 0.1\n",
     "Robot1_Odometry.dat:5: expected 3 fields (time, forward velocity, angular velocity), got 2"},
    {"odometry_too_many_fields", "Robot1_Odometry.dat", "100.0 0.1 0.2\n100.1 0.1 0.2 7\n",
     "Robot1_Odometry.dat:6: expected 3 fields (time, forward velocity, angular velocity), got 4"},
    {"odometry_not_a_number", "Robot1_Odometry.dat", "100.0 abc 0.0\n",
     "Robot1_Odometry.dat:5: field 2 (forward velocity) is not a number: 'abc'"},
    {"odometry_trailing_garbage", "Robot1_Odometry.dat", "100.0 0.1 0.0x\n",
     "Robot1_Odometry.dat:5: field 3 (angular velocity) is not a number: '0.0x'"},
    {"odometry_nan", "Robot1_Odometry.dat", "100.0 nan 0.0\n",
     "Robot1_Odometry.dat:5: field 2 (forward velocity) is not finite: 'nan'"},
    {"odometry_time_backwards", "Robot1_Odometry.dat", "100.0 0.1 0.0\n\n# comment\n99.5 0.1 0.0\n",
     "Robot1_Odometry.dat:8: time goes backwards: 99.5 after 100"},
    {"odometry_empty", "Robot1_Odometry.dat", "# only comments\n", "Robot1_Odometry.dat:5: no odometry in the file"},
    {"groundtruth_inf", "Robot2_Groundtruth.dat", "99.9 1.0 0.0 inf\n",
     "Robot2_Groundtruth.dat:5: field 4 (orientation) is not finite: 'inf'"},
    {"groundtruth_overflow", "Robot2_Groundtruth.dat", "99.9 1e999 0.0 0.0\n",
     "Robot2_Groundtruth.dat:5: field 2 (x) is not finite: '1e999'"},
    {"groundtruth_field_count", "Robot2_Groundtruth.dat", "99.9 1.0 0.0\n",
     "Robot2_Groundtruth.dat:5: expected 4 fields (time, x, y, orientation), got 3"},
    {"measurement_time_backwards", "Robot1_Measurement.dat", "100.2 41 1.5 0.1\n100.1 99 1.5 0.1\n",
     "Robot1_Measurement.dat:6: time goes backwards: 100.1 after 100.2"},
    {"measurement_barcode_not_integer", "Robot1_Measurement.dat", "100.2 41.5 1.5 0.1\n",
     "Robot1_Measurement.dat:5: field 2 (barcode) is not an integer: '41.5'"},
    {"measurement_negative_range", "Robot1_Measurement.dat", "100.2 41 -1.5 0.1\n",
     "Robot1_Measurement.dat:5: range must be >= 0, got -1.5"},
    {"measurement_bearing_nan", "Robot1_Measurement.dat", "100.2 41 1.5 NaN\n",
     "Robot1_Measurement.dat:5: field 4 (bearing) is not finite: 'NaN'"},
    {"barcodes_duplicate_barcode", "Barcodes.dat", "1 5\n2 5\n3 41\n",
     "Barcodes.dat:6: barcode 5 is listed twice (subjects 1 and 2)"},
    {"barcodes_duplicate_subject", "Barcodes.dat", "1 5\n1 14\n3 41\n", "Barcodes.dat:6: subject 1 is listed twice"},
    {"barcodes_bad_subject", "Barcodes.dat", "x 5\n", "Barcodes.dat:5: field 1 (subject) is not an integer: 'x'"},
    {"barcodes_missing", "Barcodes.dat", nullptr, "Barcodes.dat:0: cannot open the file"},
    {"landmark_negative_sigma", "Landmark_Groundtruth.dat", "3 1.0 2.0 -0.001 0.002\n",
     "Landmark_Groundtruth.dat:5: a standard deviation must be >= 0"},
    {"landmark_field_count", "Landmark_Groundtruth.dat", "3 1.0 2.0 0.001\n",
     "Landmark_Groundtruth.dat:5: expected 5 fields (subject, x, y, x std-dev, y std-dev), got 4"},
    {"landmark_twice", "Landmark_Groundtruth.dat", "3 1.0 2.0 0.001 0.001\n3 1.0 2.0 0.001 0.001\n",
     "Landmark_Groundtruth.dat:6: landmark 3 is listed twice"},
    {"landmark_without_barcode", "Landmark_Groundtruth.dat", "7 1.0 2.0 0.001 0.001\n",
     "Landmark_Groundtruth.dat:0: landmark 7 has no barcode in"},
    {"robot_file_unknown_robot", "Robot9_Odometry.dat", "100.0 0.1 0.0\n",
     "Robot9_Odometry.dat:0: unknown robot file: robot 9 has no barcode in"},
    {"robot_number_out_of_range", "Robot99999999999_Odometry.dat", "100.0 0.1 0.0\n",  // fuzz_mrclam crash
     "Robot99999999999_Odometry.dat:0: unknown robot file: robot number 99999999999 is out of range"},
    {"robot_file_is_landmark", "Robot3_Odometry.dat", "100.0 0.1 0.0\n",
     "Robot3_Odometry.dat:0: unknown robot file: subject 3 is a landmark in"},
    {"robot_file_bad_name", "Robot1_Odom.dat", "100.0 0.1 0.0\n",
     "Robot1_Odom.dat:0: unknown robot file (expected RobotN_Odometry.dat, RobotN_Measurement.dat or "
     "RobotN_Groundtruth.dat)"},
    {"robot_file_missing", "Robot2_Groundtruth.dat", nullptr,
     "Robot2_Groundtruth.dat:0: missing: robot 2 has other files but not this one"},
};

}  // namespace

TEST(MrclamReader, ReadsTheSmallValidDataset) {
  const auto dir = write_dataset("valid", valid_files());
  const Dataset d = read_mrclam(dir.string());
  EXPECT_EQ(d.robot_ids(), (std::vector<int>{1, 2}));
  ASSERT_EQ(d.landmarks.size(), 1u);
  EXPECT_DOUBLE_EQ(d.landmarks.at(3).position.y(), 2.0);
  EXPECT_DOUBLE_EQ(d.landmarks.at(3).sigma.y(), 0.002);
  const auto& r1 = d.robots.at(1);
  ASSERT_EQ(r1.odometry.size(), 2u);
  EXPECT_DOUBLE_EQ(r1.odometry[1].omega, 0.1);
  ASSERT_EQ(r1.measurements.size(), 1u);
  EXPECT_EQ(r1.measurements[0].subject, 3);
  EXPECT_EQ(r1.measurements[0].line, 5);
  EXPECT_EQ(r1.ignored_measurements, 1);
  EXPECT_EQ(r1.ignored_by_barcode.at(99), 1);
  EXPECT_EQ(d.robots.at(2).measurements.at(0).subject, 1);
  EXPECT_DOUBLE_EQ(d.time_origin(), 99.9);
  EXPECT_DOUBLE_EQ(d.time_end(), 101.0);
}

TEST(MrclamReader, ToleratesCommentsTabsSpacesTrailingBlanksAndCrlf) {
  auto files = valid_files();
  files["Robot1_Odometry.dat"] =
      "# comment\r\n   # indented comment\r\n\r\n100.0\t\t0.1   0.0   \r\n  \t \r\n  100.5 0.2\t0.1\t\r\n";
  files["Barcodes.dat"] = "1 5\r\n2\t14 \r\n 3 41";  // no final newline
  const auto dir = write_dataset("tolerant", files);
  const Dataset d = read_mrclam(dir.string());
  const auto& od = d.robots.at(1).odometry;
  ASSERT_EQ(od.size(), 2u);
  EXPECT_DOUBLE_EQ(od[0].t, 100.0);
  EXPECT_DOUBLE_EQ(od[0].v, 0.1);
  EXPECT_DOUBLE_EQ(od[1].v, 0.2);
  EXPECT_DOUBLE_EQ(od[1].omega, 0.1);
  EXPECT_EQ(d.barcode_to_subject.size(), 3u);
}

TEST(MrclamReader, BrokenFilesNameFileLineAndProblem) {
  for (const auto& c : kBroken) {
    SCOPED_TRACE(c.name);
    auto files = valid_files();
    if (c.content) files[c.file] = kHeader + c.content;
    else files.erase(c.file);
    const auto dir = write_dataset(c.name, files);
    try {
      read_mrclam(dir.string());
      ADD_FAILURE() << c.name << ": no error, expected '" << c.expected << "'";
    } catch (const DatasetError& e) {
      const std::string what = e.what();
      const std::string expected = (dir / c.expected).string();
      EXPECT_NE(what.find(expected), std::string::npos) << "got:      " << what << "\nexpected: " << expected;
      EXPECT_EQ(what.rfind((dir / c.file).string(), 0), 0u) << what;
    }
  }
}

TEST(MrclamReader, NotADirectory) {
  EXPECT_THROW(read_mrclam("/nonexistent/coopnav/mrclam"), DatasetError);
}

TEST(MrclamReader, Dataset6Counts) {
  COOPNAV_REQUIRE_MRCLAM6(d);
  EXPECT_EQ(d->robot_ids(), (std::vector<int>{1, 2, 3, 4, 5}));
  EXPECT_EQ(d->landmarks.size(), 15u);
  EXPECT_EQ(d->barcode_to_subject.size(), 20u);
  for (int s = 6; s <= 20; ++s) EXPECT_TRUE(d->is_landmark(s)) << s;
  // Data lines of the five measurement files: 1942 + 4031 + 5627 + 2399 + 5378.
  EXPECT_EQ(static_cast<long>(d->measurement_count()) + d->ignored_measurements(), 19377);
  EXPECT_GT(d->ignored_measurements(), 0) << "dataset 6 has readings of barcodes that are not in Barcodes.dat";
  EXPECT_EQ(d->robots.at(1).odometry.size(), 61785u);
  EXPECT_EQ(d->robots.at(4).groundtruth.size(), 61714u);
  EXPECT_NEAR(d->time_origin(), 1248444175.103, 1e-6);
  EXPECT_NEAR(d->time_end() - d->time_origin(), 900.0, 1e-3);
  long robot_readings = 0;
  for (const auto& [id, r] : d->robots) {
    for (const auto& m : r.measurements) {
      if (d->is_robot(m.subject)) ++robot_readings;
      EXPECT_NE(m.subject, id);
    }
  }
  EXPECT_GT(robot_readings, 1000);
  std::printf("dataset 6: %zu readings kept (%ld of robots), %ld ignored barcodes\n", d->measurement_count(),
              robot_readings, d->ignored_measurements());
}
