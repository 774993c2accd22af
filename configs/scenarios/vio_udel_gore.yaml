# C-VIO paper (Zhu et al., ICRA 2021), Sec. V-A, "Udel_gore": a team of three robots, robot 1 on the ground truth of
# the Gore Hall dataset of the University of Delaware (240 m, three floors), robots 2 and 3 on copies with orientation and position offsets (our choice: the
# paper does not give them). All parameters are Table I (the defaults; written out here for the reader).
# `coopnav mc` / `coopnav run`: each robot its own MSCKF (the paper's "OpenVINS" baseline); CEC-VIO in process:
# build/bin/cec_vio_accuracy configs/scenarios/vio_udel_gore.yaml; DISC-VIO: build/bin/disc_vio_accuracy
# configs/scenarios/vio_udel_gore.yaml (docs/cooperative_vio.md).
name: vio_udel_gore
type: vio
seed: 1
trajectory: udel_gore              # <data>/trajectories/udel_gore.txt (COOPNAV_DATA_DIR or ../shared/data: docs/conventions.md)
robots:
  - id: 1
  - id: 2
    offset: {x: 1.0, y: -1.0, z: 0.0, yaw_deg: 10}
  - id: 3
    offset: {x: -1.0, y: 1.0, z: 0.5, yaw_deg: -10}
simulation: {cam_rate: 10, imu_rate: 200, features_per_frame: 120, pixel_sigma: 1.0}
imu_noise: {gyro_white: 1.6968e-04, gyro_walk: 1.9393e-05, accel_white: 2.0e-03, accel_walk: 3.0e-03}
estimator:
  clones: 12
  fej: true
  calibration: {time_offset: true, extrinsics: true, intrinsics: true}
metrics:
  rpe_segments: [8, 16, 24, 32, 40]
