# Indelman et al. (IJRR 2012) section 7.2: two aerial robots on one straight north-heading path at 50 m/s, 500 m
# above the ground, robot I 2 s ahead; Table 2 errors; robot II updated with three-view measurements of robot I's
# images at the times of our Figure 7 schedule (the paper's is not in the text). All keys: configs/scenarios/README.md.
name: graph_formation
type: graph
seed: 1
duration: 100
