# vio_ci.yaml on rendered images (docs/IMAGES.md): the same world, robots and estimator, but every frame is rendered
# (coopnav_render: one textured disk per map point) and tracked by the visual front end (FAST + KLT + RANSAC, 150
# features, window 11), and the two robots' common features come from ORB matching, not from the map ids.
# `coopnav mc configs/scenarios/vio_ci_rendered.yaml --runs 10` beside the same on vio_ci.yaml.
name: vio_ci_rendered
type: vio
seed: 2
trajectory: udel_gore
duration: 15
robots:
  - id: 1
  - id: 2
    offset: {x: 0.5, y: 0.5, z: 0.0, yaw_deg: 5}
simulation: {measurements: rendered, image_noise: 2.0, patch_px: 20, max_features: 150}
estimator: {pixel_sigma: 0.5}   # tuned on runs 0-3 (0.5 vs 1.0; docs/IMAGES.md); vio_ci: 1 (the simulated noise)
metrics:
  rpe_segments: [2, 5]
