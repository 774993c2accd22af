# Sixteen robots with a random measurement graph, for the multi-process tests (16 agent processes).
# Relative measurements of every kind both ways, absolute position for robots 1 and 9, robot 16 leaving
# the team for good at t = 15 s. All values are our choice.
name: random_16robots
seed: 16
dt: 0.1
duration: 30
initial_estimate: sampled

robots:
  - id: 1
    initial_pose: {x: 8.00, y: 0.00, heading_deg: 90.0}
    initial_sigma: {x: 0.06, y: 0.06, heading_deg: 1.5}
    motion: {type: random_walk, speed: 0.31, max_turn_rate_deg: 20, change_every: 2.0,
             box: {x_min: -15, x_max: 15, y_min: -15, y_max: 15}}
    odometry_noise: {speed_fraction: 0.055, speed_abs: 0.005, turn_rate_deg: 0.75}
    measurement_noise:
      relative_pose: {x: 0.05, y: 0.05, heading_deg: 1.5}
      relative_position: {x: 0.06, y: 0.06}
      range: {range: 0.07}
      bearing: {bearing_deg: 1.5}
      range_bearing: {range: 0.07, bearing_deg: 1.5}
      absolute_position: {x: 0.15, y: 0.15}
  - id: 2
    initial_pose: {x: 7.39, y: 3.06, heading_deg: 112.5}
    initial_sigma: {x: 0.07, y: 0.07, heading_deg: 2.0}
    motion: {type: random_walk, speed: 0.32, max_turn_rate_deg: 20, change_every: 2.0,
             box: {x_min: -15, x_max: 15, y_min: -15, y_max: 15}}
    odometry_noise: {speed_fraction: 0.060, speed_abs: 0.005, turn_rate_deg: 1.00}
    measurement_noise:
      relative_pose: {x: 0.06, y: 0.06, heading_deg: 2.0}
      relative_position: {x: 0.05, y: 0.05}
      range: {range: 0.09}
      bearing: {bearing_deg: 2.0}
      range_bearing: {range: 0.09, bearing_deg: 2.0}
  - id: 3
    initial_pose: {x: 5.66, y: 5.66, heading_deg: 135.0}
    initial_sigma: {x: 0.08, y: 0.08, heading_deg: 1.0}
    motion: {type: random_walk, speed: 0.33, max_turn_rate_deg: 20, change_every: 2.0,
             box: {x_min: -15, x_max: 15, y_min: -15, y_max: 15}}
    odometry_noise: {speed_fraction: 0.065, speed_abs: 0.005, turn_rate_deg: 1.25}
    measurement_noise:
      relative_pose: {x: 0.04, y: 0.04, heading_deg: 1.0}
      relative_position: {x: 0.06, y: 0.06}
      range: {range: 0.05}
      bearing: {bearing_deg: 2.5}
      range_bearing: {range: 0.05, bearing_deg: 2.5}
  - id: 4
    initial_pose: {x: 3.06, y: 7.39, heading_deg: 157.5}
    initial_sigma: {x: 0.05, y: 0.05, heading_deg: 1.5}
    motion: {type: random_walk, speed: 0.34, max_turn_rate_deg: 20, change_every: 2.0,
             box: {x_min: -15, x_max: 15, y_min: -15, y_max: 15}}
    odometry_noise: {speed_fraction: 0.070, speed_abs: 0.005, turn_rate_deg: 0.50}
    measurement_noise:
      relative_pose: {x: 0.05, y: 0.05, heading_deg: 1.5}
      relative_position: {x: 0.05, y: 0.05}
      range: {range: 0.07}
      bearing: {bearing_deg: 1.0}
      range_bearing: {range: 0.07, bearing_deg: 1.0}
  - id: 5
    initial_pose: {x: 0.00, y: 8.00, heading_deg: 180.0}
    initial_sigma: {x: 0.06, y: 0.06, heading_deg: 2.0}
    motion: {type: random_walk, speed: 0.35, max_turn_rate_deg: 20, change_every: 2.0,
             box: {x_min: -15, x_max: 15, y_min: -15, y_max: 15}}
    odometry_noise: {speed_fraction: 0.050, speed_abs: 0.005, turn_rate_deg: 0.75}
    measurement_noise:
      relative_pose: {x: 0.06, y: 0.06, heading_deg: 2.0}
      relative_position: {x: 0.06, y: 0.06}
      range: {range: 0.09}
      bearing: {bearing_deg: 1.5}
      range_bearing: {range: 0.09, bearing_deg: 1.5}
  - id: 6
    initial_pose: {x: -3.06, y: 7.39, heading_deg: -157.5}
    initial_sigma: {x: 0.07, y: 0.07, heading_deg: 1.0}
    motion: {type: random_walk, speed: 0.36, max_turn_rate_deg: 20, change_every: 2.0,
             box: {x_min: -15, x_max: 15, y_min: -15, y_max: 15}}
    odometry_noise: {speed_fraction: 0.055, speed_abs: 0.005, turn_rate_deg: 1.00}
    measurement_noise:
      relative_pose: {x: 0.04, y: 0.04, heading_deg: 1.0}
      relative_position: {x: 0.05, y: 0.05}
      range: {range: 0.05}
      bearing: {bearing_deg: 2.0}
      range_bearing: {range: 0.05, bearing_deg: 2.0}
  - id: 7
    initial_pose: {x: -5.66, y: 5.66, heading_deg: -135.0}
    initial_sigma: {x: 0.08, y: 0.08, heading_deg: 1.5}
    motion: {type: random_walk, speed: 0.37, max_turn_rate_deg: 20, change_every: 2.0,
             box: {x_min: -15, x_max: 15, y_min: -15, y_max: 15}}
    odometry_noise: {speed_fraction: 0.060, speed_abs: 0.005, turn_rate_deg: 1.25}
    measurement_noise:
      relative_pose: {x: 0.05, y: 0.05, heading_deg: 1.5}
      relative_position: {x: 0.06, y: 0.06}
      range: {range: 0.07}
      bearing: {bearing_deg: 2.5}
      range_bearing: {range: 0.07, bearing_deg: 2.5}
  - id: 8
    initial_pose: {x: -7.39, y: 3.06, heading_deg: -112.5}
    initial_sigma: {x: 0.05, y: 0.05, heading_deg: 2.0}
    motion: {type: random_walk, speed: 0.38, max_turn_rate_deg: 20, change_every: 2.0,
             box: {x_min: -15, x_max: 15, y_min: -15, y_max: 15}}
    odometry_noise: {speed_fraction: 0.065, speed_abs: 0.005, turn_rate_deg: 0.50}
    measurement_noise:
      relative_pose: {x: 0.06, y: 0.06, heading_deg: 2.0}
      relative_position: {x: 0.05, y: 0.05}
      range: {range: 0.09}
      bearing: {bearing_deg: 1.0}
      range_bearing: {range: 0.09, bearing_deg: 1.0}
  - id: 9
    initial_pose: {x: -8.00, y: 0.00, heading_deg: -90.0}
    initial_sigma: {x: 0.06, y: 0.06, heading_deg: 1.0}
    motion: {type: random_walk, speed: 0.39, max_turn_rate_deg: 20, change_every: 2.0,
             box: {x_min: -15, x_max: 15, y_min: -15, y_max: 15}}
    odometry_noise: {speed_fraction: 0.070, speed_abs: 0.005, turn_rate_deg: 0.75}
    measurement_noise:
      relative_pose: {x: 0.04, y: 0.04, heading_deg: 1.0}
      relative_position: {x: 0.06, y: 0.06}
      range: {range: 0.05}
      bearing: {bearing_deg: 1.5}
      range_bearing: {range: 0.05, bearing_deg: 1.5}
      absolute_position: {x: 0.15, y: 0.15}
  - id: 10
    initial_pose: {x: -7.39, y: -3.06, heading_deg: -67.5}
    initial_sigma: {x: 0.07, y: 0.07, heading_deg: 1.5}
    motion: {type: random_walk, speed: 0.40, max_turn_rate_deg: 20, change_every: 2.0,
             box: {x_min: -15, x_max: 15, y_min: -15, y_max: 15}}
    odometry_noise: {speed_fraction: 0.050, speed_abs: 0.005, turn_rate_deg: 1.00}
    measurement_noise:
      relative_pose: {x: 0.05, y: 0.05, heading_deg: 1.5}
      relative_position: {x: 0.05, y: 0.05}
      range: {range: 0.07}
      bearing: {bearing_deg: 2.0}
      range_bearing: {range: 0.07, bearing_deg: 2.0}
  - id: 11
    initial_pose: {x: -5.66, y: -5.66, heading_deg: -45.0}
    initial_sigma: {x: 0.08, y: 0.08, heading_deg: 2.0}
    motion: {type: random_walk, speed: 0.41, max_turn_rate_deg: 20, change_every: 2.0,
             box: {x_min: -15, x_max: 15, y_min: -15, y_max: 15}}
    odometry_noise: {speed_fraction: 0.055, speed_abs: 0.005, turn_rate_deg: 1.25}
    measurement_noise:
      relative_pose: {x: 0.06, y: 0.06, heading_deg: 2.0}
      relative_position: {x: 0.06, y: 0.06}
      range: {range: 0.09}
      bearing: {bearing_deg: 2.5}
      range_bearing: {range: 0.09, bearing_deg: 2.5}
  - id: 12
    initial_pose: {x: -3.06, y: -7.39, heading_deg: -22.5}
    initial_sigma: {x: 0.05, y: 0.05, heading_deg: 1.0}
    motion: {type: random_walk, speed: 0.42, max_turn_rate_deg: 20, change_every: 2.0,
             box: {x_min: -15, x_max: 15, y_min: -15, y_max: 15}}
    odometry_noise: {speed_fraction: 0.060, speed_abs: 0.005, turn_rate_deg: 0.50}
    measurement_noise:
      relative_pose: {x: 0.04, y: 0.04, heading_deg: 1.0}
      relative_position: {x: 0.05, y: 0.05}
      range: {range: 0.05}
      bearing: {bearing_deg: 1.0}
      range_bearing: {range: 0.05, bearing_deg: 1.0}
  - id: 13
    initial_pose: {x: -0.00, y: -8.00, heading_deg: 0.0}
    initial_sigma: {x: 0.06, y: 0.06, heading_deg: 1.5}
    motion: {type: random_walk, speed: 0.43, max_turn_rate_deg: 20, change_every: 2.0,
             box: {x_min: -15, x_max: 15, y_min: -15, y_max: 15}}
    odometry_noise: {speed_fraction: 0.065, speed_abs: 0.005, turn_rate_deg: 0.75}
    measurement_noise:
      relative_pose: {x: 0.05, y: 0.05, heading_deg: 1.5}
      relative_position: {x: 0.06, y: 0.06}
      range: {range: 0.07}
      bearing: {bearing_deg: 1.5}
      range_bearing: {range: 0.07, bearing_deg: 1.5}
  - id: 14
    initial_pose: {x: 3.06, y: -7.39, heading_deg: 22.5}
    initial_sigma: {x: 0.07, y: 0.07, heading_deg: 2.0}
    motion: {type: random_walk, speed: 0.44, max_turn_rate_deg: 20, change_every: 2.0,
             box: {x_min: -15, x_max: 15, y_min: -15, y_max: 15}}
    odometry_noise: {speed_fraction: 0.070, speed_abs: 0.005, turn_rate_deg: 1.00}
    measurement_noise:
      relative_pose: {x: 0.06, y: 0.06, heading_deg: 2.0}
      relative_position: {x: 0.05, y: 0.05}
      range: {range: 0.09}
      bearing: {bearing_deg: 2.0}
      range_bearing: {range: 0.09, bearing_deg: 2.0}
  - id: 15
    initial_pose: {x: 5.66, y: -5.66, heading_deg: 45.0}
    initial_sigma: {x: 0.08, y: 0.08, heading_deg: 1.0}
    motion: {type: random_walk, speed: 0.45, max_turn_rate_deg: 20, change_every: 2.0,
             box: {x_min: -15, x_max: 15, y_min: -15, y_max: 15}}
    odometry_noise: {speed_fraction: 0.050, speed_abs: 0.005, turn_rate_deg: 1.25}
    measurement_noise:
      relative_pose: {x: 0.04, y: 0.04, heading_deg: 1.0}
      relative_position: {x: 0.06, y: 0.06}
      range: {range: 0.05}
      bearing: {bearing_deg: 2.5}
      range_bearing: {range: 0.05, bearing_deg: 2.5}
  - id: 16
    initial_pose: {x: 7.39, y: -3.06, heading_deg: 67.5}
    initial_sigma: {x: 0.05, y: 0.05, heading_deg: 1.5}
    motion: {type: random_walk, speed: 0.46, max_turn_rate_deg: 20, change_every: 2.0,
             box: {x_min: -15, x_max: 15, y_min: -15, y_max: 15}}
    odometry_noise: {speed_fraction: 0.055, speed_abs: 0.005, turn_rate_deg: 0.50}
    measurement_noise:
      relative_pose: {x: 0.05, y: 0.05, heading_deg: 1.5}
      relative_position: {x: 0.05, y: 0.05}
      range: {range: 0.07}
      bearing: {bearing_deg: 1.0}
      range_bearing: {range: 0.07, bearing_deg: 1.0}
    leave_at: 15          # leaves the team for good halfway

schedule:
  - random_graph:
      probability: 0.004  # per ordered pair (a, b) and step (about 1 measurement per step)
      kinds: [relative_pose, relative_position, range, bearing, range_bearing]
  - {observer: 1, kind: absolute_position, from: 2, period: 1.0}
  - {observer: 9, kind: absolute_position, from: 5, to: 25, period: 0.5}
