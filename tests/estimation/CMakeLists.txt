# Tests of common/estimation. The reference filter and the drivers live in test_support.hpp.
coopnav_add_gtest(NAME test_estimation_equivalence
  SOURCES test_equivalence.cpp
  LIBS coopnav_estimation coopnav_sim coopnav_io
  LABELS estimation TIMEOUT 300)
coopnav_add_gtest(NAME test_estimation_agents
  SOURCES test_agents.cpp
  LIBS coopnav_estimation coopnav_convert coopnav_sim coopnav_io
  LABELS estimation TIMEOUT 300)
coopnav_add_gtest(NAME test_estimation_monte_carlo
  SOURCES test_monte_carlo.cpp
  LIBS coopnav_estimation coopnav_eval coopnav_sim coopnav_io
  LABELS estimation TIMEOUT 600)
coopnav_add_gtest(NAME test_estimation_gate
  SOURCES test_gate.cpp
  LIBS coopnav_estimation
  LABELS estimation TIMEOUT 60)
