# vio_udel_gore.yaml (three robots on the Gore Hall trajectory, Table I) on rendered images (docs/IMAGES.md): every
# frame rendered (coopnav_render) and tracked by the visual front end (FAST + KLT + RANSAC, 150 features, window 11),
# the robots' common features (CEC-VIO, DISC-VIO) from ORB matching instead of the map ids.
# The figures of docs/IMAGES.md: build/bin/rendered_vio_figures configs/scenarios/vio_udel_gore_rendered.yaml
#   --duration 30 --algorithms msckf,cec,disc (ideal | rendered side by side); `coopnav mc` runs it too.
name: vio_udel_gore_rendered
type: vio
seed: 1
trajectory: udel_gore
robots:
  - id: 1
  - id: 2
    offset: {x: 1.0, y: -1.0, z: 0.0, yaw_deg: 10}
  - id: 3
    offset: {x: -1.0, y: 1.0, z: 0.5, yaw_deg: -10}
simulation: {cam_rate: 10, imu_rate: 200, features_per_frame: 120, pixel_sigma: 1.0,
             measurements: rendered, image_noise: 2.0, patch_px: 20, max_features: 150}
imu_noise: {gyro_white: 1.6968e-04, gyro_walk: 1.9393e-05, accel_white: 2.0e-03, accel_walk: 3.0e-03}
estimator:
  clones: 12
  pixel_sigma: 0.5   # tuned on vio_ci_rendered runs 0-3 (docs/IMAGES.md); vio_udel_gore: 1 (the simulated noise)
  fej: true
  calibration: {time_offset: true, extrinsics: true, intrinsics: true}
metrics:
  rpe_segments: [8, 16, 24, 32, 40]
