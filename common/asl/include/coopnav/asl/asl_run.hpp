// A EuRoC / TUM VI directory (ASL layout, datasets/euroc.hpp) as the input of a visual-inertial run, and the
// evaluation of the run against its ground truth in the conventions of the field (issue 19, "Images in, poses out").
//
// Input (make_asl_input): the images of cam0 (and cam1 for a team of two) go through the front end
// (frontend/feature_tracker.hpp: FAST over a grid, KLT, RANSAC on F; one tracker per camera), each image becoming a
// vio::CameraFrame of raw distorted pixels under the tracker's ids; the IMU samples are cut into the frames as a
// recorded OpenVINS stream's are (vio_sim/recorded_stream.hpp: those up to t_cam + 0.1 s with each image). The
// filter starts from the ground truth at the first image (the test of the C-VIO paper's real data, Zhu et al.
// Sec. V-B): pose, velocity and, where the file has them (EuRoC's 17 columns), the biases; calibration from the
// sensor.yaml files (T_BS, intrinsics), held fixed. The first image is at the initial time, so the filter uses the
// images after it (MsckfNode skips an image at or before its start).
//
// Two robots (cam0 = robot 1, cam1 = robot 2): both "robots" carry the body's one IMU, so their states are the same
// true IMU pose, each with its own camera (T_B_C0, T_B_C1: the known rigid offset). Cross-robot common features come
// from frontend::CrossMatcher at every stereo pair (same time stamp); a cam1 track that the matcher pairs with a cam0
// track is given the cam0 track's id for its whole life (the cam0 id it was matched with most often; each cam0 id
// to at most one cam1 track), so that CEC-VIO's centre and DISC-VIO's neighbours see one feature id, as the
// simulator's landmark ids. This uses the whole run's matches to name a track (offline); a live team would rename on
// the first match. The matches are checked against the stereo geometry the code does not use for matching: Sampson
// error of the T_B_C0, T_B_C1 epipolar constraint below 2 px and a triangulated depth of 0.3-30 m in cam0.
// The shared IMU makes the two robots' propagation noise one noise, while CEC-VIO and DISC-VIO model it as
// independent (docs/REAL_DATA.md, "Two robots on one IMU").
//
// Time: filter times are seconds since the first image of the run, (t_ns - t0_ns) 1e-9, so that IMU intervals keep
// full precision; result files carry the dataset's absolute stamps.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "coopnav/data/run_input.hpp"
#include "coopnav/datasets/euroc.hpp"
#include "coopnav/eval/alignment.hpp"
#include "coopnav/eval/rpe.hpp"
#include "coopnav/frontend/cross_matcher.hpp"
#include "coopnav/frontend/feature_tracker.hpp"
#include "coopnav/vio/vio_estimator.hpp"

namespace coopnav::asl {

/// True if `directory` (or its mav0/) has cam0/data.csv and imu0/data.csv: how `coopnav run --dataset` tells an ASL
/// directory from the other layouts.
bool is_asl_dataset(const std::string& directory);

struct AslOptions {
  std::optional<std::string> ground_truth;        ///< a CSV instead of the directory's (EuRoC 17 or TUM VI 8 columns)
  std::optional<std::string> camera_calibration;  ///< a coopnav calibration file instead of the sensor.yaml files
  double start_s = 0.0;     ///< the run starts this long after the first cam0 image
  double duration_s = 0.0;  ///< and lasts this long (0: to the last image)
  bool two_robots = false;  ///< cam0 and cam1 as robots 1 and 2 (needs cam1)
  frontend::TrackerOptions tracker;  ///< cam1's first_id is moved to its own range
  frontend::MatcherOptions matcher;
  /// A cam1 track takes a cam0 track's id only if the matcher paired them in at least this many stereo pairs.
  int min_association_votes = 3;
  int max_clones = 11;        ///< the sliding window of Zhu et al. Sec. V-B ("sliding window with size 11")
  double pixel_sigma = 1.0;   ///< Table I
  bool zupt = false;          ///< zero-velocity updates (vio/updater_zupt.hpp; not in the paper)
  /// The first image's prior (rad, m, m/s, rad/s, m/s^2): the ground truth's own accuracy, not a perturbation.
  double sigma_theta = 1e-3, sigma_pos = 1e-3, sigma_vel = 1e-2, sigma_bg = 1e-3, sigma_ba = 1e-2;
};

/// The front end's figures on one camera.
struct CameraTrackStats {
  std::string camera;
  int frames = 0;
  double features_per_frame = 0.0;
  long track_ids = 0;
  double mean_track_length = 0.0;  ///< observations per id
  double ms_p50 = 0.0, ms_p95 = 0.0;  ///< tracking + rejection + extraction per image
  double imread_ms = 0.0;             ///< mean per image
};

/// Cross-robot matching of the stereo pairs (two robots).
struct CrossMatchStats {
  int pairs = 0;                ///< stereo pairs matched (same time stamp in cam0 and cam1)
  long candidates = 0;          ///< descriptor matches before RANSAC
  long matches = 0;             ///< after RANSAC
  long consistent = 0;          ///< of the matches: Sampson < 2 px of the T_B_C stereo geometry, depth 0.3-30 m
  long associations = 0;        ///< cam1 tracks renamed to a cam0 track's id
  long association_observations = 0;  ///< stereo pairs where both tracks of an association are seen
  long association_consistent = 0;    ///< of those: consistent with the stereo geometry
  double ms_p50 = 0.0, ms_p95 = 0.0;  ///< description + matching + RANSAC per pair
  double matches_per_pair() const { return pairs ? static_cast<double>(matches) / pairs : 0.0; }
  double precision() const { return matches ? static_cast<double>(consistent) / static_cast<double>(matches) : 0.0; }
};

struct AslInput {
  datasets::EurocSequence sequence;
  std::int64_t t0_ns = 0;  ///< the time origin of the filter times
  data::RunInput run;      ///< robot 1 (cam0) [and robot 2 (cam1)], algorithm-independent
  std::map<int, std::vector<std::int64_t>> frame_ns;  ///< per robot: its frames' stamps
  std::map<int, std::string> camera_of;               ///< robot -> "cam0"
  std::vector<CameraTrackStats> tracks;               ///< per robot's camera
  std::optional<CrossMatchStats> cross;               ///< two robots
  std::vector<std::int64_t> initial_ns;               ///< per robot: the stamp of its initial state (= frame 0)
  double front_end_s = 0.0;                           ///< wall time of reading images and the front end
};

/// Reads `directory` (read_euroc: rows of data.csv whose image file is absent are skipped, with the lines listed in
/// the sequence), runs the front end and builds the run input. `progress(done, total)` after every image. Throws
/// datasets::DatasetError naming the file for a bad or missing file or image, no ground truth (give one in the
/// options), a window without images, a first image outside the ground truth, two robots without cam1.
AslInput make_asl_input(const std::string& directory, const AslOptions& options,
                        const std::function<void(int, int)>& progress = {});

/// One processed image of one robot.
struct AslFrameRecord {
  int frame = 0;  ///< index into the robot's frames
  std::int64_t t_ns = 0;
  eval::Pose3 estimate;     ///< IMU pose in the world (Hamilton body -> world)
  eval::Pose3 truth;        ///< ground truth interpolated at t_ns
  Eigen::VectorXd x;        ///< protocol::imu_estimate: [Log(R_G_I) p v bg ba]
  Eigen::MatrixXd P;        ///< 15x15
  vio::FrameResult result;
};

struct AslRunResult {
  std::string algorithm;
  std::map<int, std::vector<AslFrameRecord>> robots;
  double wall_s = 0.0;
};

/// Runs `algorithm` ("msckf", "cec_vio", "disc_vio") over the input through the in-process team runner (the
/// protocol nodes of `coopnav mc`); `on_frame` after every processed image. Throws std::invalid_argument for a
/// cooperative algorithm on one robot.
AslRunResult run_asl(const AslInput& input, const std::string& algorithm,
                     const std::function<void(int, const AslFrameRecord&)>& on_frame = {});

/// The figures of one robot's run against its ground truth.
struct AslEvaluation {
  int frames = 0;
  double duration_s = 0.0;
  double path_length_m = 0.0;  ///< along the ground truth
  eval::AteResult ate;         ///< 4-DoF aligned (eval/alignment.hpp)
  /// Without alignment (the filter starts at the truth): RMSE and the error at the last image.
  double rmse_position_m = 0.0, rmse_orientation_deg = 0.0;
  double final_position_m = 0.0, final_orientation_deg = 0.0;
  double max_position_m = 0.0;
  double anees_ori = 0.0, anees_pos = 0.0;  ///< 3 dof each; JPL dtheta in the IMU frame as the filter's
  std::vector<eval::RpeErrors> rpe_distance;  ///< segments in metres along the truth
  std::vector<eval::RpeErrors> rpe_time;      ///< segments in seconds
  double features_used_per_frame = 0.0;
  double features_rejected_per_frame = 0.0;  ///< chi-square gate and triangulation
  int zupt_frames = 0;        ///< images handled by a zero-velocity update instead of the MSCKF
  double ms_per_frame = 0.0;  ///< propagation + update + marginalization, mean
};

/// rpe_lengths_m: ov_eval's EuRoC lengths by default; rpe_durations_s: elapsed-time segments.
AslEvaluation evaluate_asl(const std::vector<AslFrameRecord>& records,
                           const std::vector<double>& rpe_lengths_m = {8, 16, 24, 32, 40},
                           const std::vector<double>& rpe_durations_s = {1, 2, 4});

}  // namespace coopnav::asl
