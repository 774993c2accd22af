# coopnav_datasets: readers of real datasets (UTIAS MRCLAM), their replay as a data::RunInput,
# the replay's config file, and the noise estimation from ground truth; the reader of recorded OpenVINS streams
# (openvins_stream.hpp; its run and evaluation are vio_sim/recorded_stream.hpp).
add_library(coopnav_datasets STATIC
  src/mrclam.cpp
  src/mrclam_run.cpp
  src/mrclam_config.cpp
  src/mrclam_noise.cpp
  src/openvins_stream.cpp)
target_include_directories(coopnav_datasets PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coopnav_datasets
  PUBLIC coopnav_data coopnav_vio coopnav_estimation coopnav_models coopnav_io Eigen3::Eigen
  PRIVATE yaml-cpp)
target_compile_options(coopnav_datasets PRIVATE ${COOPNAV_WARNINGS})
