# coopnav_vio_sim: 3D visual-inertial simulator (the ov_core Simulator role): cubic B-spline SE(3) trajectory
# through a TUM ground truth, IMU with white noise and bias random walks, pinhole camera with radial-tangential or
# equidistant distortion over a static map, seeded initial states. Depends on coopnav_vio (types, camera model).
add_library(coopnav_vio_sim
  src/bspline_se3.cpp
  src/vio_simulator.cpp
  src/run.cpp
  src/team.cpp
  src/cec_run.cpp
  src/disc_run.cpp
  src/evaluation.cpp
  src/recorded_stream.cpp)
target_include_directories(coopnav_vio_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coopnav_vio_sim PUBLIC coopnav_vio coopnav_data coopnav_protocol coopnav_io coopnav_eval coopnav_eval_run coopnav_datasets coopnav_models Eigen3::Eigen)
target_compile_options(coopnav_vio_sim PRIVATE ${COOPNAV_WARNINGS})
set_target_properties(coopnav_vio_sim PROPERTIES POSITION_INDEPENDENT_CODE ON)
