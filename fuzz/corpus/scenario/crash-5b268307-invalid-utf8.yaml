name: München
seed: 1
dt: 0.1
duration: 2
robots:
  - id: 1
    initial_pose: {x: 0, y: 0, heading_deg: 0}
    motion: {type: constant, speed: 0.4, turn_rate_deg: 4}
    odometry_noise: {speed_fraction: 0.1, turn_rate_deg: 1}
