# Kia, Rounds, Martinez, "Cooperative Localization for Mobile Agents", IEEE CSM 2016, Fig. 3 / Fig. 4:
# three unicycles, EKF CL with and without past correlations.
# From the paper: odometry sigma_V = 0.1 V, sigma_omega = 1, 1, 0.5 deg/s; relative-pose noise
# (0.05 m, 0.05 m, 1 deg), (0.05 m, 0.05 m, 2 deg), (0.07 m, 0.07 m, 1.5 deg) for observers 1, 2, 3;
# robot 1 absolute position sigma 0.1 m; schedule 1->2 on [10, 90) s, 3->1 on [90, 110) s, 1->1 on [190, 240) s.
# OUR CHOICE (the paper does not give them): the motions, dt, the 300 s duration, the initial poses and sigmas,
# and measuring at every step while a window is open.
name: kia_fig3
seed: 3
dt: 0.1
duration: 300
initial_estimate: sampled

robots:
  - id: 1
    initial_pose: {x: 0.0, y: 0.0, heading_deg: 0}
    initial_sigma: {x: 0.1, y: 0.1, heading_deg: 2}
    motion: {type: constant, speed: 0.4, turn_rate_deg: 4}      # our choice: a circle of radius ~5.7 m
    odometry_noise: {speed_fraction: 0.1, turn_rate_deg: 1.0}
    measurement_noise:
      relative_pose: {x: 0.05, y: 0.05, heading_deg: 1.0}
      absolute_position: {x: 0.1, y: 0.1}
  - id: 2
    initial_pose: {x: 4.0, y: -3.0, heading_deg: 30}
    initial_sigma: {x: 0.1, y: 0.1, heading_deg: 2}
    motion: {type: constant, speed: 0.35, turn_rate_deg: -3}    # our choice: radius ~6.7 m, clockwise
    odometry_noise: {speed_fraction: 0.1, turn_rate_deg: 1.0}
    measurement_noise:
      relative_pose: {x: 0.05, y: 0.05, heading_deg: 2.0}
  - id: 3
    initial_pose: {x: -3.0, y: 4.0, heading_deg: -45}
    initial_sigma: {x: 0.1, y: 0.1, heading_deg: 2}
    motion:                                                     # our choice: straight legs and arcs
      type: segments
      repeat: true
      segments:
        - {duration: 20, speed: 0.5, turn_rate_deg: 0}
        - {duration: 20, speed: 0.4, turn_rate_deg: 9}
    odometry_noise: {speed_fraction: 0.1, turn_rate_deg: 0.5}
    measurement_noise:
      relative_pose: {x: 0.07, y: 0.07, heading_deg: 1.5}

schedule:
  - {observer: 1, target: 2, kind: relative_pose, from: 10, to: 90}
  - {observer: 3, target: 1, kind: relative_pose, from: 90, to: 110}
  - {observer: 1, kind: absolute_position, from: 190, to: 240}
