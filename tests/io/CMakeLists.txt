coopnav_add_gtest(NAME test_io_scenario
  SOURCES test_scenario.cpp test_scenario_errors.cpp test_fuzz_regressions.cpp
  LIBS coopnav_io coopnav_models)
coopnav_add_gtest(NAME test_io_results SOURCES test_results.cpp LIBS coopnav_io)
coopnav_add_gtest(NAME test_io_vio_scenario SOURCES test_vio_scenario.cpp LIBS coopnav_io)
coopnav_add_gtest(NAME test_io_fault_plan SOURCES test_fault_plan.cpp LIBS coopnav_io)
coopnav_add_gtest(NAME test_io_graph_scenario SOURCES test_graph_scenario.cpp LIBS coopnav_io)
