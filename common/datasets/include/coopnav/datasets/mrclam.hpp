// Reader of the UTIAS Multi-Robot Cooperative Localization and Mapping dataset (MRCLAM; Leung, Halpern,
// Barfoot, Liu, "The UTIAS multi-robot cooperative localization and mapping dataset", IJRR 30(8), 2011),
// in its published text format. One dataset directory holds
//
//   Barcodes.dat               subject  barcode            subjects 1-5 robots, 6-20 landmarks (in the published sets)
//   Landmark_Groundtruth.dat   subject  x  y  sigma_x  sigma_y      (m; Vicon survey of each landmark)
//   RobotN_Odometry.dat        t  v  omega                          (s, m/s, rad/s; commanded, ~67 Hz)
//   RobotN_Measurement.dat     t  barcode  range  bearing           (s, m, rad; 2.6-6.3 Hz)
//   RobotN_Groundtruth.dat     t  x  y  theta                       (s, m, m, rad; Vicon, ~100 Hz)
//
// Robots are found by file name (RobotN_*.dat, N = the robot's subject number, any N listed in Barcodes.dat
// that is not a landmark), so any directory in the same format works (all nine published sets, subsets of
// robots). Landmarks are the subjects of Landmark_Groundtruth.dat.
//
// Tolerated: comment lines (first non-blank character '#'), blank lines, fields separated by any mix of tabs
// and spaces, leading/trailing blanks, CRLF line ends. Measurements of a barcode that is not in Barcodes.dat
// are not errors (the published sets contain such misreads): they are dropped and counted per robot.
// Anything else malformed is a DatasetError "<file>:<line>: <what>" (wrong field count, not a number,
// NaN/Inf, time going backwards, negative range or sigma, duplicate subject or barcode, unknown robot file,
// a robot with a missing file, ...).
//
// Times are kept as published (Unix seconds, ~1.25e9; a double resolves them to ~0.2 us). Dataset::time_origin()
// is the earliest time stamp in any robot file; the replay (mrclam_run.hpp) counts time from it.
#pragma once

#include <Eigen/Dense>
#include <map>
#include <string>
#include <vector>

#include "coopnav/datasets/dataset_error.hpp"

namespace coopnav::datasets {

struct OdometryRecord {
  double t = 0.0;      ///< s (Unix time)
  double v = 0.0;      ///< forward speed, m/s
  double omega = 0.0;  ///< turn rate, rad/s
};

struct MeasurementRecord {
  double t = 0.0;        ///< s (Unix time)
  int barcode = 0;       ///< as published
  int subject = 0;       ///< Barcodes.dat subject of `barcode` (a robot or a landmark)
  double range = 0.0;    ///< m
  double bearing = 0.0;  ///< rad, in the observer's frame
  int line = 0;          ///< line of the file (for diagnostics)
};

struct PoseRecord {
  double t = 0.0;      ///< s (Unix time)
  double x = 0.0;      ///< m
  double y = 0.0;      ///< m
  double theta = 0.0;  ///< rad
};

struct Landmark {
  int subject = 0;
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  ///< m
  Eigen::Vector2d sigma = Eigen::Vector2d::Zero();     ///< published standard deviations of x and y, m
};

struct RobotData {
  int id = 0;  ///< subject number N of RobotN_*.dat
  std::vector<OdometryRecord> odometry;         ///< time order (non-decreasing)
  std::vector<MeasurementRecord> measurements;  ///< time order; only barcodes of Barcodes.dat
  std::vector<PoseRecord> groundtruth;          ///< time order
  long ignored_measurements = 0;                ///< lines with a barcode not in Barcodes.dat
  std::map<int, long> ignored_by_barcode;       ///< barcode -> count
};

struct Dataset {
  std::string directory;
  std::map<int, int> barcode_to_subject;  ///< Barcodes.dat
  std::map<int, int> subject_to_barcode;
  std::map<int, Landmark> landmarks;      ///< subject -> landmark (Landmark_Groundtruth.dat)
  std::map<int, RobotData> robots;        ///< id -> data, ascending id

  bool is_robot(int subject) const { return robots.count(subject) > 0; }
  bool is_landmark(int subject) const { return landmarks.count(subject) > 0; }
  std::vector<int> robot_ids() const;
  /// Earliest time stamp in any robot file (s, Unix time). The replay's times are relative to it.
  double time_origin() const;
  /// Latest time stamp in any robot file.
  double time_end() const;
  /// Sum of RobotData::ignored_measurements.
  long ignored_measurements() const;
  std::size_t measurement_count() const;
};

/// Reads a whole dataset directory (see the file comment). Throws DatasetError.
Dataset read_mrclam(const std::string& directory);

// The single-file readers read_mrclam uses (public for tests and tools). Each throws DatasetError naming `path`.
std::map<int, int> read_barcodes(const std::string& path);  ///< barcode -> subject
std::map<int, Landmark> read_landmarks(const std::string& path);
std::vector<OdometryRecord> read_odometry(const std::string& path);
std::vector<PoseRecord> read_groundtruth(const std::string& path);
/// Measurements whose barcode is in `barcode_to_subject`; the others are counted into `robot`'s ignored_*.
void read_measurements(const std::string& path, const std::map<int, int>& barcode_to_subject, RobotData& robot);

}  // namespace coopnav::datasets
