# Short VIO scenario for tests and demos: two robots (one trajectory and an offset copy) on 15 s of udel_gore.
name: vio_ci
type: vio
seed: 2
trajectory: udel_gore
duration: 15
robots:
  - id: 1
  - id: 2
    offset: {x: 0.5, y: 0.5, z: 0.0, yaw_deg: 5}
metrics:
  rpe_segments: [2, 5]
