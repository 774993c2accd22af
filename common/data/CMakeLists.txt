# coopnav_data: the input of a team run (RunInput, TeamConfig), below the protocol layer and the data sources.
add_library(coopnav_data INTERFACE)
target_include_directories(coopnav_data INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coopnav_data INTERFACE coopnav_estimation coopnav_vio coopnav_models coopnav_transport coopnav_graph Eigen3::Eigen)
