coopnav_add_gtest(NAME test_sim
  SOURCES test_simulator.cpp
  LIBS coopnav_sim coopnav_io coopnav_models)
