# Eight robots with a random measurement graph, for exactness tests (centralized EKF vs IMDCL vs CEC, ...).
# Every kind of relative measurement in both directions, absolute position for robots 1 and 2, two known
# landmarks for robot 3, heterogeneous noises, and robot 8 leaving the team for good at t = 30 s.
# All values are our choice.
name: random_8robots
seed: 8
dt: 0.1
duration: 60
initial_estimate: sampled

robots:
  - id: 1
    initial_pose: {x: 6.0, y: 0.0, heading_deg: 90}
    initial_sigma: {x: 0.05, y: 0.05, heading_deg: 1.0}
    motion: {type: random_walk, speed: 0.30, max_turn_rate_deg: 20, change_every: 2.0,
             box: {x_min: -12, x_max: 12, y_min: -12, y_max: 12}}
    odometry_noise: {speed_fraction: 0.05, speed_abs: 0.005, turn_rate_deg: 0.5}
    measurement_noise:
      relative_pose: {x: 0.05, y: 0.05, heading_deg: 1.0}
      relative_position: {x: 0.05, y: 0.05}
      range: {range: 0.05}
      bearing: {bearing_deg: 1.0}
      range_bearing: {range: 0.05, bearing_deg: 1.0}
      absolute_position: {x: 0.1, y: 0.1}
  - id: 2
    initial_pose: {x: 4.24, y: 4.24, heading_deg: 135}
    initial_sigma: {x: 0.06, y: 0.06, heading_deg: 1.5}
    motion: {type: constant, speed: 0.32, turn_rate_deg: -4}
    odometry_noise: {speed_fraction: 0.06, speed_abs: 0.005, turn_rate_deg: 0.75}
    measurement_noise:
      relative_pose: {x: 0.08, y: 0.06, heading_deg: 2.0}
      relative_position: {x: 0.08, y: 0.06}
      range: {range: 0.1}
      bearing: {bearing_deg: 2.0}
      range_bearing: {range: 0.1, bearing_deg: 2.0}
      absolute_position: {x: 0.2, y: 0.2}
  - id: 3
    initial_pose: {x: 0.0, y: 6.0, heading_deg: 180}
    initial_sigma: {x: 0.07, y: 0.07, heading_deg: 2.0}
    motion:
      type: segments
      repeat: true
      segments:
        - {duration: 10, speed: 0.40, turn_rate_deg: 0}
        - {duration: 8, speed: 0.3, turn_rate_deg: 12}
    odometry_noise: {speed_fraction: 0.07, speed_abs: 0.005, turn_rate_deg: 1.0}
    measurement_noise:
      relative_pose: {x: 0.04, y: 0.04, heading_deg: 0.5}
      relative_position: {x: 0.04, y: 0.04}
      range: {range: 0.03}
      bearing: {bearing_deg: 0.5}
      range_bearing: {range: 0.03, bearing_deg: 0.5}
      known_landmark: {range: 0.05, bearing_deg: 1.0}
  - id: 4
    initial_pose: {x: -4.24, y: 4.24, heading_deg: -135}
    initial_sigma: {x: 0.08, y: 0.08, heading_deg: 2.5}
    motion: {type: random_walk, speed: 0.36, max_turn_rate_deg: 20, change_every: 2.0,
             box: {x_min: -12, x_max: 12, y_min: -12, y_max: 12}}
    odometry_noise: {speed_fraction: 0.08, speed_abs: 0.005, turn_rate_deg: 1.25}
    measurement_noise:
      relative_pose: {x: 0.1, y: 0.1, heading_deg: 3.0}
      relative_position: {x: 0.1, y: 0.1}
      range: {range: 0.15}
      bearing: {bearing_deg: 3.0}
      range_bearing: {range: 0.15, bearing_deg: 3.0}
  - id: 5
    initial_pose: {x: -6.0, y: 0.0, heading_deg: -90}
    initial_sigma: {x: 0.09, y: 0.09, heading_deg: 3.0}
    motion: {type: constant, speed: 0.38, turn_rate_deg: 7}
    odometry_noise: {speed_fraction: 0.09, speed_abs: 0.005, turn_rate_deg: 1.5}
    measurement_noise:
      relative_pose: {x: 0.06, y: 0.09, heading_deg: 1.5}
      relative_position: {x: 0.06, y: 0.09}
      range: {range: 0.07}
      bearing: {bearing_deg: 1.5}
      range_bearing: {range: 0.07, bearing_deg: 1.5}
  - id: 6
    initial_pose: {x: -4.24, y: -4.24, heading_deg: -45}
    initial_sigma: {x: 0.10, y: 0.10, heading_deg: 3.5}
    motion:
      type: segments
      repeat: true
      segments:
        - {duration: 10, speed: 0.40, turn_rate_deg: 0}
        - {duration: 8, speed: 0.3, turn_rate_deg: -12}
    odometry_noise: {speed_fraction: 0.10, speed_abs: 0.005, turn_rate_deg: 1.75}
    measurement_noise:
      relative_pose: {x: 0.05, y: 0.05, heading_deg: 2.5}
      relative_position: {x: 0.05, y: 0.05}
      range: {range: 0.05}
      bearing: {bearing_deg: 2.5}
      range_bearing: {range: 0.05, bearing_deg: 2.5}
  - id: 7
    initial_pose: {x: -0.0, y: -6.0, heading_deg: 0}
    initial_sigma: {x: 0.11, y: 0.11, heading_deg: 4.0}
    motion: {type: random_walk, speed: 0.42, max_turn_rate_deg: 20, change_every: 2.0,
             box: {x_min: -12, x_max: 12, y_min: -12, y_max: 12}}
    odometry_noise: {speed_fraction: 0.11, speed_abs: 0.005, turn_rate_deg: 2.0}
    measurement_noise:
      relative_pose: {x: 0.12, y: 0.08, heading_deg: 1.0}
      relative_position: {x: 0.12, y: 0.08}
      range: {range: 0.08}
      bearing: {bearing_deg: 1.0}
      range_bearing: {range: 0.08, bearing_deg: 1.0}
  - id: 8
    initial_pose: {x: 4.24, y: -4.24, heading_deg: 45}
    initial_sigma: {x: 0.12, y: 0.12, heading_deg: 4.5}
    motion: {type: constant, speed: 0.44, turn_rate_deg: -10}
    odometry_noise: {speed_fraction: 0.12, speed_abs: 0.005, turn_rate_deg: 2.25}
    measurement_noise:
      relative_pose: {x: 0.07, y: 0.07, heading_deg: 2.0}
      relative_position: {x: 0.07, y: 0.07}
      range: {range: 0.06}
      bearing: {bearing_deg: 2.0}
      range_bearing: {range: 0.06, bearing_deg: 2.0}
    leave_at: 30          # leaves the team for good halfway

landmarks:
  - {id: 101, x: 10.0, y: 0.0, sigma: 0.02}
  - {id: 102, x: -10.0, y: 5.0, sigma: 0.0}

schedule:
  - random_graph:
      probability: 0.05   # per ordered pair (a, b) and step
      kinds: [relative_pose, relative_position, range, bearing, range_bearing]
  - {observer: 1, kind: absolute_position, from: 5, period: 1.0}
  - {observer: 2, kind: absolute_position, from: 20, to: 50, period: 0.5}
  - {observer: 3, kind: known_landmark, targets: [101, 102], period: 2.0}
