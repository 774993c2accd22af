# coopnav_vio: single-robot MSCKF visual-inertial odometry (the ov_msckf role): JPL quaternion helpers, camera
# models, the State (eqs. 1-4 of Zhu et al., ICRA 2021) with cloning/marginalization/EKF helpers, IMU propagation
# (10-12), triangulation and the MSCKF update (17-19). Pure and deterministic: no I/O.
add_library(coopnav_vio
  src/quat.cpp
  src/camera_model.cpp
  src/state.cpp
  src/state_helper.cpp
  src/state_variable.cpp
  src/propagator.cpp
  src/feature.cpp
  src/updater_msckf.cpp
  src/updater_zupt.cpp
  src/vio_estimator.cpp
  src/cross_factors.cpp
  src/cec_vio.cpp
  src/cec_centre.cpp
  src/disc_vio.cpp
  src/disc_robot.cpp
  src/comm_graph.cpp)
target_include_directories(coopnav_vio PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coopnav_vio PUBLIC coopnav_stats Eigen3::Eigen)
target_compile_options(coopnav_vio PRIVATE ${COOPNAV_WARNINGS})
set_target_properties(coopnav_vio PROPERTIES POSITION_INDEPENDENT_CODE ON)
