# MRCLAM replay configuration: noise estimated from the ground truth by coopnav-mrclam-noise
# (method: common/datasets/include/coopnav/datasets/mrclam_noise.hpp; schema: mrclam_config.hpp).
dataset: MRCLAM_Dataset6
provenance:
  command: "coopnav-mrclam-noise --data ../shared/data/mrclam/MRCLAM_Dataset6 --out configs/mrclam/dataset6.yaml"
  date: "2026-12-22T14:22:03Z"
  window: {start: 0, end: 900}   # s from the time origin 1248444175.103 (Unix s)
  model: inflate   # noise_fit.hpp
  fit_window: {start: 15.94, end: 771.86}   # s: the replay window of the fit's runs (where every robot has odometry and truth)
  method: >-
    odometry: time-averaged readings minus differentiated ground truth over windows of W = 1 s, robust sigma (1.4826 MAD) fitted as sqrt(abs^2 + (fraction |u|)^2) over bins of |u|, scaled to the white per-step sigma at dt = 0.02 s by sqrt(W/dt); range/bearing: residuals against ground truth (landmarks and robots), standard deviation of the inliers (within 5 robust sigma of the median); then every sigma (odometry, range, bearing) times c = 3.024, fitted so that the centralized EKF's mean pose NEES (3 dof, against ground truth) over the window equals 3: a covariance inflation for the time-correlated errors of odometry and readings; the gate probability unchanged.
noise:
  odometry:
    v_abs: 0.153266            # m/s
    v_fraction: 0.926114
    omega_abs_deg: 33.3077    # deg/s
    omega_fraction: 2.94606
  range: 0.473921               # m
  bearing_deg: 1.89955
replay:
  dt: 0.02
  with_landmarks: true
  robot_to_robot: true
  compensate_observer_motion: true
  odometry_delay_s: 0   # estimate_odometry_delay (mrclam_run.hpp)
  initial_sigma: {x: 0.02, y: 0.02, heading_deg: 1.0}
  gate:
    enabled: true
    probability: 0.997
    # A robot whose own readings have all been rejected for after_s (and at least min_rejections of them) gets
    # extra process noise on its own pose, sized so that the last rejected reading would look typical, at most
    # these sigmas (estimation/common.hpp, GateRecoveryOptions).
    recovery: {enabled: true, after_s: 5, min_rejections: 10, position_sigma_max: 1.0, heading_sigma_max_deg: 90}
  ci: {weight: optimize, criterion: trace, relative_update: per_robot}
estimates:   # what was measured (informational; odometry at W, in m/s and deg/s)
  odometry_window_s: 1
  sigma_scale: 3.02425   # c of the model (1: as estimated at W)
  odometry_windows: 4246
  v_error:
    n: 4246
    median: 1.27244e-05
    mad_sigma: 0.0076534
    inlier_std: 0.0108521
    outlier_fraction: 0.007301
  omega_error_deg:
    n: 4246
    median: 0.0783154
    mad_sigma: 0.893731
    inlier_std: 1.4127
    outlier_fraction: 0.07254
  v_sigma_constant: 0.0076534
  v_sigma_fraction_of_speed: 0.122388
  omega_sigma_constant_deg: 0.893731
  omega_sigma_fraction_of_rate: 0.370802
  sigma_by_window:   # W: [sigma_v, sigma_omega_deg] at W, and scaled to dt
    "0.1": {at_window: [0.0124762, 3.39124], at_dt: [0.0278977, 7.58303]}
    "0.2": {at_window: [0.00801008, 1.77701], at_dt: [0.0253301, 5.61941]}
    "0.5": {at_window: [0.00728414, 1.15688], at_dt: [0.0364207, 5.7844]}
    "1": {at_window: [0.0076534, 0.893731], at_dt: [0.0541177, 6.31963]}
    "2": {at_window: [0.00836284, 0.76115], at_dt: [0.0836284, 7.6115]}
    "5": {at_window: [0.00776646, 0.623149], at_dt: [0.122798, 9.85285]}
  range_landmarks:
    n: 15337
    median: 0.0121503
    mad_sigma: 0.131422
    inlier_std: 0.168318
    outlier_fraction: 0.005477
  bearing_landmarks_deg:
    n: 15337
    median: -0.0818788
    mad_sigma: 0.477833
    inlier_std: 0.648956
    outlier_fraction: 0.01017
  range_robots:
    n: 3896
    median: 0.0312482
    mad_sigma: 0.0946323
    inlier_std: 0.10975
    outlier_fraction: 0.007957
  bearing_robots_deg:
    n: 3896
    median: -0.131349
    mad_sigma: 0.375372
    inlier_std: 0.513863
    outlier_fraction: 0.02746
  outlier_fraction_landmarks: 0.01532
  outlier_fraction_robots: 0.03414
  ignored_barcodes: 6
  scale_fit:   # (c, statistic) of every run of the centralized EKF in the search
    - [0.25, 378.574]
    - [16, 0.18055]
    - [3.47079, 2.29643]
    - [3.02425, 3.02005]
