# Five robots for 900 s at 50 Hz with measurement statistics that do not change along the run: for the
# step-rate benchmark (bench/step_rate.py --scenario), where a whole MRCLAM run cannot tell a slow-down caused by
# the run's length from one caused by its data (dataset 6 has 66 % more robot-to-robot readings in its last
# tenth than in its first). Densities as dataset 6's (BENCHMARKS.md, step rate): about 0.1 robot-to-robot
# range-bearing readings per step (random graph, 20 ordered pairs) and 0.36 landmark readings per step (each
# robot one landmark every 0.28 s, cycling through four). All values are our choice.
name: stationary_5robots
seed: 13
dt: 0.02
duration: 900
initial_estimate: sampled

robots:
  - id: 1
    initial_pose: {x: 1.0, y: 0.0, heading_deg: 90}
    initial_sigma: {x: 0.05, y: 0.05, heading_deg: 2.0}
    motion: {type: random_walk, speed: 0.15, max_turn_rate_deg: 20, change_every: 2.0,
             box: {x_min: -3, x_max: 3, y_min: -4, y_max: 4}}
    odometry_noise: {speed_fraction: 0.1, speed_abs: 0.005, turn_rate_deg: 2.0}
    measurement_noise:
      range_bearing: {range: 0.05, bearing_deg: 2.0}
      known_landmark: {range: 0.05, bearing_deg: 2.0}
  - id: 2
    initial_pose: {x: 0.3, y: 1.0, heading_deg: 160}
    initial_sigma: {x: 0.05, y: 0.05, heading_deg: 2.0}
    motion: {type: random_walk, speed: 0.15, max_turn_rate_deg: 20, change_every: 2.0,
             box: {x_min: -3, x_max: 3, y_min: -4, y_max: 4}}
    odometry_noise: {speed_fraction: 0.1, speed_abs: 0.005, turn_rate_deg: 2.0}
    measurement_noise:
      range_bearing: {range: 0.05, bearing_deg: 2.0}
      known_landmark: {range: 0.05, bearing_deg: 2.0}
  - id: 3
    initial_pose: {x: -0.8, y: 0.6, heading_deg: 230}
    initial_sigma: {x: 0.05, y: 0.05, heading_deg: 2.0}
    motion: {type: random_walk, speed: 0.15, max_turn_rate_deg: 20, change_every: 2.0,
             box: {x_min: -3, x_max: 3, y_min: -4, y_max: 4}}
    odometry_noise: {speed_fraction: 0.1, speed_abs: 0.005, turn_rate_deg: 2.0}
    measurement_noise:
      range_bearing: {range: 0.05, bearing_deg: 2.0}
      known_landmark: {range: 0.05, bearing_deg: 2.0}
  - id: 4
    initial_pose: {x: -0.8, y: -0.6, heading_deg: 300}
    initial_sigma: {x: 0.05, y: 0.05, heading_deg: 2.0}
    motion: {type: random_walk, speed: 0.15, max_turn_rate_deg: 20, change_every: 2.0,
             box: {x_min: -3, x_max: 3, y_min: -4, y_max: 4}}
    odometry_noise: {speed_fraction: 0.1, speed_abs: 0.005, turn_rate_deg: 2.0}
    measurement_noise:
      range_bearing: {range: 0.05, bearing_deg: 2.0}
      known_landmark: {range: 0.05, bearing_deg: 2.0}
  - id: 5
    initial_pose: {x: 0.3, y: -1.0, heading_deg: 20}
    initial_sigma: {x: 0.05, y: 0.05, heading_deg: 2.0}
    motion: {type: random_walk, speed: 0.15, max_turn_rate_deg: 20, change_every: 2.0,
             box: {x_min: -3, x_max: 3, y_min: -4, y_max: 4}}
    odometry_noise: {speed_fraction: 0.1, speed_abs: 0.005, turn_rate_deg: 2.0}
    measurement_noise:
      range_bearing: {range: 0.05, bearing_deg: 2.0}
      known_landmark: {range: 0.05, bearing_deg: 2.0}

landmarks:
  - {id: 101, x: 4.0, y: 0.0, sigma: 0.0}
  - {id: 102, x: 0.0, y: 5.0, sigma: 0.0}
  - {id: 103, x: -4.0, y: 0.0, sigma: 0.0}
  - {id: 104, x: 0.0, y: -5.0, sigma: 0.0}

schedule:
  - random_graph:
      probability: 0.005   # per ordered pair (a, b) and step: 20 pairs, 0.1 readings per step
      kinds: [range_bearing]
  - {observer: 1, kind: known_landmark, targets: [101, 102, 103, 104], period: 0.28, alternate_every: 0.28, from: 0.04}
  - {observer: 2, kind: known_landmark, targets: [101, 102, 103, 104], period: 0.28, alternate_every: 0.28, from: 0.08}
  - {observer: 3, kind: known_landmark, targets: [101, 102, 103, 104], period: 0.28, alternate_every: 0.28, from: 0.12}
  - {observer: 4, kind: known_landmark, targets: [101, 102, 103, 104], period: 0.28, alternate_every: 0.28, from: 0.16}
  - {observer: 5, kind: known_landmark, targets: [101, 102, 103, 104], period: 0.28, alternate_every: 0.28, from: 0.20}
