# The section 7.2 formation, 35 s and three updates of robot II: for tests and `coopnav run` demos.
name: graph_formation_short
type: graph
seed: 1
duration: 35
schedule:
  - [8.6, 9.6, 12.0]
  - [17.2, 18.7, 21.5]
  - [29.5, 30.3, 32.5]
