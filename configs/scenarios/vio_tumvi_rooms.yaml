# Three different trajectories in one place: the TUM VI room1, room2 and room3 ground truths (one motion-capture
# frame), the setting of the C-VIO real-world test (Sec. V-B), here simulated: one map seen by the three robots,
# TUM VI-like fisheye camera (equidistant model), Table I noise. Independent MSCKF per robot.
name: vio_tumvi_rooms
type: vio
seed: 5
robots:
  - {id: 1, trajectory: dataset-room1_512_16}
  - {id: 2, trajectory: dataset-room2_512_16}
  - {id: 3, trajectory: dataset-room3_512_16}
simulation: {distortion: equidistant}
metrics:
  rpe_segments: [5, 10, 20, 40]
