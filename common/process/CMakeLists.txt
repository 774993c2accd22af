# coopnav_process: what the agent and fusion-center processes share (CLI, logging, liveliness, where the
# sensor data comes from) and the launcher of a team of processes.
add_library(coopnav_process STATIC src/process.cpp src/launcher.cpp src/team_source.cpp src/latency_log.cpp
  src/fault_injector.cpp)
target_include_directories(coopnav_process PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coopnav_process PUBLIC coopnav_transport coopnav_protocol coopnav_datasets coopnav_sim
  coopnav_vio_sim coopnav_io CLI11::CLI11 spdlog::spdlog)
target_compile_options(coopnav_process PRIVATE ${COOPNAV_WARNINGS})
target_compile_definitions(coopnav_process PRIVATE COOPNAV_SOURCE_DIR_FOR_CONFIGS="${PROJECT_SOURCE_DIR}")
