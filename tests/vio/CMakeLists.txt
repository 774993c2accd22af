# VIO tests: Jacobians vs central differences, covariance vs Monte Carlo, the variable-ordered EKF update vs the
# dense textbook update, simulator, filter consistency and online calibration (the last two need
# <data>/trajectories, <data> the data directory (COOPNAV_DATA_DIR, by default ../shared/data; docs/conventions.md,
# "Data"): skipped with a message if it is absent, failed under COOPNAV_REQUIRE_DATA=1, tests/support/test_data.hpp).
coopnav_add_gtest(NAME test_vio_models SOURCES test_vio_models.cpp LIBS coopnav_vio coopnav_models TIMEOUT 60)
coopnav_add_gtest(NAME test_vio_propagation SOURCES test_vio_propagation.cpp
  LIBS coopnav_vio coopnav_models coopnav_eval TIMEOUT 120)
coopnav_add_gtest(NAME test_vio_sim SOURCES test_vio_sim.cpp LIBS coopnav_vio_sim TIMEOUT 60)
coopnav_add_gtest(NAME test_vio_update SOURCES test_vio_update.cpp LIBS coopnav_vio coopnav_models TIMEOUT 60)
coopnav_add_gtest(NAME test_vio_filter SOURCES test_vio_filter.cpp LIBS coopnav_vio_sim coopnav_eval TIMEOUT 180)
coopnav_add_gtest(NAME test_vio_team SOURCES test_vio_team.cpp LIBS coopnav_vio_sim TIMEOUT 60)
coopnav_add_gtest(NAME test_vio_observability SOURCES test_vio_observability.cpp
  LIBS coopnav_vio_sim coopnav_eval TIMEOUT 120)
coopnav_add_gtest(NAME test_vio_hover SOURCES test_vio_hover.cpp LIBS coopnav_vio_sim coopnav_eval TIMEOUT 120)
coopnav_add_gtest(NAME test_vio_runner SOURCES test_vio_runner.cpp LIBS coopnav_vio_sim coopnav_protocol coopnav_sim coopnav_io
  TIMEOUT 120)
coopnav_add_gtest(NAME test_cec_vio_nodes SOURCES test_cec_vio_nodes.cpp LIBS coopnav_vio_sim coopnav_protocol coopnav_sim coopnav_io
  TIMEOUT 120)
coopnav_add_gtest(NAME test_cec_vio SOURCES test_cec_vio.cpp LIBS coopnav_vio coopnav_models TIMEOUT 120)
coopnav_add_gtest(NAME test_cec_vio_team SOURCES test_cec_vio_team.cpp LIBS coopnav_vio_sim coopnav_io TIMEOUT 300)
coopnav_add_gtest(NAME test_disc_vio SOURCES test_disc_vio.cpp LIBS coopnav_vio_sim coopnav_io coopnav_models TIMEOUT 120)
coopnav_add_gtest(NAME test_disc_vio_nodes SOURCES test_disc_vio_nodes.cpp LIBS coopnav_vio_sim coopnav_protocol coopnav_sim coopnav_io coopnav_eval
  TIMEOUT 240)
coopnav_add_gtest(NAME test_vio_recorded_stream SOURCES test_recorded_stream.cpp LIBS coopnav_vio_sim coopnav_io
  TIMEOUT 120)
