# coopnav_eval: metrics of the field for localization results (cf. ov_eval): position RMSE (m), heading RMSE
# (deg, wrapped), NEES per step, average NEES over Monte Carlo runs with two-sided chi-square bounds, and
# time-series accumulators over runs. The chi-square distribution itself lives in coopnav_stats
# (stats/chi_square.hpp), which the estimators' gates use too.
add_library(coopnav_eval src/metrics.cpp src/rpe.cpp src/alignment.cpp)
target_include_directories(coopnav_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coopnav_eval PUBLIC coopnav_stats coopnav_models Eigen3::Eigen)
target_compile_options(coopnav_eval PRIVATE ${COOPNAV_WARNINGS})
set_target_properties(coopnav_eval PROPERTIES POSITION_INDEPENDENT_CODE ON)
