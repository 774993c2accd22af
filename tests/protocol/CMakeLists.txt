coopnav_add_gtest(NAME test_protocol SOURCES test_team_runner.cpp
  LIBS coopnav_protocol coopnav_io LABELS protocol)
coopnav_add_gtest(NAME test_protocol_faults SOURCES test_protocol_faults.cpp
  LIBS coopnav_protocol coopnav_io LABELS protocol)
coopnav_add_gtest(NAME test_protocol_deaths SOURCES test_protocol_deaths.cpp
  LIBS coopnav_protocol coopnav_io LABELS protocol)
coopnav_add_gtest(NAME test_protocol_parts SOURCES test_protocol_parts.cpp test_graph_convert.cpp
  LIBS coopnav_protocol LABELS protocol)
coopnav_add_gtest(NAME test_graph_team SOURCES test_graph_team.cpp
  LIBS coopnav_protocol coopnav_process coopnav_io coopnav_stats LABELS protocol graph)
