# coopnav_models: planar motion and measurement models, Jacobian checker, deterministic RNG,
# and the sensor-data types every estimator consumes. Depends on Eigen only.
add_library(coopnav_models
  src/angles.cpp
  src/unicycle.cpp
  src/measurement_models.cpp
  src/random.cpp
  src/sensor_data.cpp)
target_include_directories(coopnav_models PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coopnav_models PUBLIC Eigen3::Eigen)
target_compile_options(coopnav_models PRIVATE ${COOPNAV_WARNINGS})
set_target_properties(coopnav_models PROPERTIES POSITION_INDEPENDENT_CODE ON)
