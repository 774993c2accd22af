# The section 7.2 formation with a long baseline: robot I's images 8 s and 9.5 s before robot II's (robot II at t3
# 300 m past robot I at t2, instead of the default schedule's 20-55 m). docs/GRAPH.md: with the short baselines the
# linearization of (87) fails late (robot II's error relative to robot I is then comparable to the baseline);
# with this one robot II stays consistent through 95 s.
name: graph_formation_long_baseline
type: graph
seed: 1
duration: 100
schedule:
  - [2.5, 4.0, 12.0]
  - [12.0, 13.5, 21.5]
  - [23.0, 24.5, 32.5]
  - [34.0, 35.5, 43.5]
  - [44.5, 46.0, 54.0]
  - [53.0, 54.5, 62.5]
  - [66.0, 67.5, 75.5]
  - [76.5, 78.0, 86.0]
  - [85.5, 87.0, 95.0]
