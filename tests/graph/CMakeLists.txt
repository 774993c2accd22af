coopnav_add_gtest(NAME test_graph
  SOURCES test_inertial.cpp test_three_view.cpp test_error_ledger.cpp test_cross_covariance.cpp test_graph_protocol.cpp test_formation.cpp test_fixed_lag_smoother.cpp
  LIBS coopnav_graph coopnav_models coopnav_stats
  LABELS graph)
