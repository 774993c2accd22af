# coopnav_graph: the models of Indelman, Gurfil, Rivlin, Rotstein, "Graph-Based Distributed Cooperative Navigation
# for a General Multi-Robot Measurement Model" (IJRR 2012): the inertial navigation error state (53)-(57) with a
# strapdown INS in NED, and the three-view multi-robot measurement of Appendix C (79)-(89), the
# graph of section 3.3 and the on-demand cross-covariance of Algorithms 1-3. Depends on models only.
add_library(coopnav_graph
  src/inertial.cpp
  src/ins_track.cpp
  src/three_view.cpp
  src/error_ledger.cpp
  src/cooperative_graph.cpp
  src/cross_covariance.cpp
  src/graph_protocol.cpp
  src/three_view_update.cpp
  src/formation.cpp
  src/fixed_lag_smoother.cpp)
target_include_directories(coopnav_graph PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coopnav_graph PUBLIC coopnav_models Eigen3::Eigen)
target_compile_options(coopnav_graph PRIVATE ${COOPNAV_WARNINGS})
set_target_properties(coopnav_graph PROPERTIES POSITION_INDEPENDENT_CODE ON)
