# coopnav_eval_run: metrics of a finished run directory (RUN/agent_<id>/state.csv + truth.tum, see
# io/results.hpp), written into RUN/summary.json under "metrics", and the launcher of the plot scripts
# in tools/plot/ (an interpreter that imports matplotlib; plotting never fails the command).
# Used by `coopnav eval`, `coopnav run` (after the processes end) and `coopnav mc` (plots).
add_library(coopnav_eval_run src/run_dir.cpp src/plotting.cpp)
target_include_directories(coopnav_eval_run PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coopnav_eval_run PUBLIC coopnav_eval coopnav_io nlohmann_json::nlohmann_json Eigen3::Eigen
  PRIVATE spdlog::spdlog)
target_compile_options(coopnav_eval_run PRIVATE ${COOPNAV_WARNINGS})
target_compile_definitions(coopnav_eval_run PRIVATE COOPNAV_PLOT_SCRIPT_DIR="${PROJECT_SOURCE_DIR}/tools/plot")
set_target_properties(coopnav_eval_run PROPERTIES POSITION_INDEPENDENT_CODE ON)
