# Kia et al., IEEE CSM 2016, Fig. 7: IMDCL versus the loosely coupled CI-based DCL of [25].
# Same robots, motions and noises as kia_fig3.yaml. From the paper: starting at t = 10 s robot 3 takes persistent
# relative measurements, alternating every 50 s between robot 1 and robot 2 (1 on [10, 60), 2 on [60, 110), ...).
# OUR CHOICE: motions, dt, duration, initial poses/sigmas (as in kia_fig3.yaml), measuring at every step.
# The paper averages 50 Monte Carlo runs: runs differ in the noise streams (sim::StreamOptions::run), not the world.
name: kia_fig7
seed: 7
dt: 0.1
duration: 300
initial_estimate: sampled
algorithm_options:
  ci_weight: optimize      # CI baseline: choose the weight minimizing trace (or give a number such as 0.5)
  monte_carlo_runs: 50

robots:
  - id: 1
    initial_pose: {x: 0.0, y: 0.0, heading_deg: 0}
    initial_sigma: {x: 0.1, y: 0.1, heading_deg: 2}
    motion: {type: constant, speed: 0.4, turn_rate_deg: 4}
    odometry_noise: {speed_fraction: 0.1, turn_rate_deg: 1.0}
    measurement_noise:
      relative_pose: {x: 0.05, y: 0.05, heading_deg: 1.0}
      absolute_position: {x: 0.1, y: 0.1}
  - id: 2
    initial_pose: {x: 4.0, y: -3.0, heading_deg: 30}
    initial_sigma: {x: 0.1, y: 0.1, heading_deg: 2}
    motion: {type: constant, speed: 0.35, turn_rate_deg: -3}
    odometry_noise: {speed_fraction: 0.1, turn_rate_deg: 1.0}
    measurement_noise:
      relative_pose: {x: 0.05, y: 0.05, heading_deg: 2.0}
  - id: 3
    initial_pose: {x: -3.0, y: 4.0, heading_deg: -45}
    initial_sigma: {x: 0.1, y: 0.1, heading_deg: 2}
    motion:
      type: segments
      repeat: true
      segments:
        - {duration: 20, speed: 0.5, turn_rate_deg: 0}
        - {duration: 20, speed: 0.4, turn_rate_deg: 9}
    odometry_noise: {speed_fraction: 0.1, turn_rate_deg: 0.5}
    measurement_noise:
      relative_pose: {x: 0.07, y: 0.07, heading_deg: 1.5}

schedule:
  - {observer: 3, targets: [1, 2], alternate_every: 50, kind: relative_pose, from: 10}
