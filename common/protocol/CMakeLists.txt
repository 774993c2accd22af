# coopnav_convert: the one conversion between the wire (IDL types) and the plain types of the estimators.
add_library(coopnav_convert STATIC src/convert.cpp)
target_include_directories(coopnav_convert PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coopnav_convert PUBLIC coopnav_msgs coopnav_estimation coopnav_models Eigen3::Eigen)
target_compile_options(coopnav_convert PRIVATE ${COOPNAV_WARNINGS})

# coopnav_protocol: the message protocol of each algorithm as plain event-driven nodes over a Bus.
# One file per algorithm node; src/algorithms.cpp registers them (algorithm.hpp).
add_library(coopnav_protocol STATIC
  src/algorithms.cpp
  src/slot_schedule.cpp
  src/membership.cpp
  src/dead_reckoning_node.cpp
  src/centralized_client_node.cpp
  src/imdcl_node.cpp
  src/imdcl_row_node.cpp
  src/ci_node.cpp
  src/msckf_node.cpp
  src/cec_vio_node.cpp
  src/disc_vio_node.cpp
  src/vio_convert.cpp
  src/graph_convert.cpp
  src/graph_node.cpp
  src/graph_team.cpp
  src/fusion_center_node.cpp
  src/gate_report.cpp
  src/team_runner.cpp)
target_include_directories(coopnav_protocol PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coopnav_protocol PUBLIC coopnav_data coopnav_convert coopnav_estimation coopnav_vio coopnav_graph coopnav_transport coopnav_sim coopnav_models
  PRIVATE spdlog::spdlog)
target_compile_options(coopnav_protocol PRIVATE ${COOPNAV_WARNINGS})
