# Online calibration from a perturbed start (issue 8): one robot on udel_gore for 60 s; the initial camera-IMU time
# offset, extrinsics and intrinsics are drawn from a prior much wider than the defaults (10 ms, 1 deg, 3 cm, 5 px,
# 0.01), and the filter estimates all of them online. The calibration plot shows the error of one run with its
# +-3 sigma, and the RMSE over runs with the mean sigma.
name: vio_calibration
type: vio
seed: 3
trajectory: udel_gore
duration: 60
robots:
  - id: 1
estimator:
  calibration: {time_offset: true, extrinsics: true, intrinsics: true}
initial:
  perturbation_scale: 1.0
  sigma: {time_offset: 0.01, ext_theta_deg: 1.0, ext_pos: 0.03, focal: 5.0, center: 5.0, distortion: 0.01}
metrics:
  rpe_segments: [5, 10, 20]
