# C-VIO paper (Zhu et al., ICRA 2021), how the gain depends on the team: up to eight robots on the Gore Hall
# trajectory, robot 1 on the ground truth, the others on copies with position and yaw offsets (our choice), all
# parameters Table I (as vio_udel_gore.yaml, whose three robots are robots 1-3 here). Teams of 2, 3, 5 and 8 robots
# are subsets (`coopnav mc ... --robots 1,2,3,4,5`); docs/cooperative_vio.md, "Team size".
name: vio_udel_gore_team8
type: vio
seed: 1
trajectory: udel_gore
robots:
  - id: 1
  - id: 2
    offset: {x: 1.0, y: -1.0, z: 0.0, yaw_deg: 10}
  - id: 3
    offset: {x: -1.0, y: 1.0, z: 0.5, yaw_deg: -10}
  - id: 4
    offset: {x: 2.0, y: 0.0, z: 0.0, yaw_deg: 5}
  - id: 5
    offset: {x: 0.0, y: 2.0, z: -0.5, yaw_deg: -5}
  - id: 6
    offset: {x: -2.0, y: -1.0, z: 0.3, yaw_deg: 15}
  - id: 7
    offset: {x: 1.0, y: 2.0, z: 0.2, yaw_deg: -15}
  - id: 8
    offset: {x: -1.0, y: -2.0, z: -0.3, yaw_deg: 8}
simulation: {cam_rate: 10, imu_rate: 200, features_per_frame: 120, pixel_sigma: 1.0}
imu_noise: {gyro_white: 1.6968e-04, gyro_walk: 1.9393e-05, accel_white: 2.0e-03, accel_walk: 3.0e-03}
estimator:
  clones: 12
  fej: true
  calibration: {time_offset: true, extrinsics: true, intrinsics: true}
metrics:
  rpe_segments: [8, 16, 24, 32, 40]
