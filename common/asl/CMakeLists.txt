# coopnav_asl: a EuRoC / TUM VI directory (ASL layout) as a visual-inertial run: the front end on its images, the
# IMU, the start from ground truth (asl_run.hpp), the run through the team runner and its evaluation (4-DoF aligned
# ATE, RPE, NEES). Links OpenCV only through coopnav_frontend.
add_library(coopnav_asl STATIC src/asl_input.cpp src/asl_run.cpp)
target_include_directories(coopnav_asl PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coopnav_asl PUBLIC coopnav_frontend coopnav_datasets coopnav_vio_sim coopnav_protocol coopnav_eval
  Eigen3::Eigen)
target_compile_options(coopnav_asl PRIVATE ${COOPNAV_WARNINGS})
