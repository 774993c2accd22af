# Four aircraft on one path (robot I, robot II 2 s behind it, robots 3 and 4 each 2 s behind the one before), Table 2
# errors for robot I, robot II's for the others. Three rounds of three-view measurements; in each round three robots
# are updated at the same time (three slots in one step, ascending id), some with the images of a robot that is
# itself updated in that round (robot 3 with robot 2's, robot 4 with robot 3's). All keys: configs/scenarios/README.md.
name: graph_team4
type: graph
seed: 1
duration: 56
robots:
  - {position: 10, velocity: 0.1, attitude_deg: 0.1, drift_deg_hr: 1, bias_mg: 1}
  - {position: 100, velocity: 0.3, attitude_deg: 0.1, drift_deg_hr: 10, bias_mg: 10}
  - {position: 100, velocity: 0.3, attitude_deg: 0.1, drift_deg_hr: 10, bias_mg: 10, behind: 2}
  - {position: 100, velocity: 0.3, attitude_deg: 0.1, drift_deg_hr: 10, bias_mg: 10, behind: 2}
schedule:
  - {updated: 2, partner: 1, t: [8.6, 9.6, 12.0]}
  - {updated: 3, partner: 2, t: [8.5, 9.4, 12.0]}
  - {updated: 4, partner: 1, t: [4.0, 5.0, 12.0]}
  - {updated: 2, partner: 1, t: [28.5, 29.3, 32.0]}
  - {updated: 3, partner: 2, t: [28.6, 29.4, 32.0]}
  - {updated: 4, partner: 3, t: [28.2, 29.2, 32.0]}
  - {updated: 2, partner: 1, t: [47.4, 48.5, 51.0]}
  - {updated: 3, partner: 1, t: [45.0, 46.0, 51.0]}
  - {updated: 4, partner: 2, t: [45.5, 46.5, 51.0]}
