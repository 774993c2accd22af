// The replay's configuration file (configs/mrclam/dataset6.yaml, written by coopnav-mrclam-noise): the
// estimated noise of the dataset and the replay options. Schema (angles in degrees where the key ends in _deg):
//
//   dataset: MRCLAM_Dataset6          # informational
//   provenance: {...}                 # informational, free form: command, date, window, method
//   noise:                            # required, every key
//     odometry:
//       v_abs: 0.005                  # m/s      sigma_v = sqrt(v_abs^2 + (v_fraction |v|)^2)
//       v_fraction: 0.1               # -
//       omega_abs_deg: 2.0            # deg/s    sigma_omega = sqrt(omega_abs^2 + (omega_fraction |omega|)^2)
//       omega_fraction: 0.1           # -
//     range: 0.1                      # m
//     bearing_deg: 3.0                # deg
//   replay:                           # optional, every key optional (defaults of MrclamOptions)
//     dt: 0.02                        # s
//     start: 60                       # s from the dataset's time origin
//     duration: 60                    # s
//     with_landmarks: true
//     robot_to_robot: true
//     compensate_observer_motion: true  # move each reading to its step time with the observer's odometry
//     odometry_delay_s: 0.21          # s from an odometry stamp to the motion it commands (estimate_odometry_delay)
//     robots: [1, 2, 3, 4, 5]
//     initial_sigma: {x: 0.02, y: 0.02, heading_deg: 1.0}
//     gate: {enabled: true, probability: 0.997,
//            recovery: {enabled: true, after_s: 5, min_rejections: 10, position_sigma_max: 1.0,
//                       heading_sigma_max_deg: 90}}   # estimation/common.hpp, GateRecoveryOptions
//     ci: {weight: optimize, criterion: trace, relative_update: per_robot}
//                                     # weight: optimize or a number in (0, 1); relative_update: per_robot or
//                                     # joint_bound (ci_agent.hpp)
//   estimates: {...}                  # informational, free form (what the tool measured)
//
// Errors are io::ConfigError "<file>:<line>: <key path>: <what>", for bad YAML, a missing or unknown key,
// a value of the wrong type or out of range.
#pragma once

#include <string>

#include "coopnav/datasets/mrclam_run.hpp"
#include "coopnav/io/yaml_errors.hpp"

namespace coopnav::datasets {

struct MrclamConfig {
  MrclamOptions options;
  std::string dataset;  ///< informational
};

/// Reads a config file. Throws io::ConfigError.
MrclamConfig load_mrclam_config(const std::string& path);
/// Same from text; `file_name` is used in the errors.
MrclamConfig parse_mrclam_config(const std::string& yaml_text, const std::string& file_name);

}  // namespace coopnav::datasets
