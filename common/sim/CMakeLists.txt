# coopnav_sim: the planar multi-robot simulator (truth, odometry and measurements from a Scenario and a seed).
add_library(coopnav_sim src/simulator.cpp)
target_include_directories(coopnav_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coopnav_sim PUBLIC coopnav_models coopnav_io)
target_compile_options(coopnav_sim PRIVATE ${COOPNAV_WARNINGS})
set_target_properties(coopnav_sim PROPERTIES POSITION_INDEPENDENT_CODE ON)
