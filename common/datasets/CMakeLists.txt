# coopnav_datasets: readers of real datasets (UTIAS MRCLAM), their replay as a data::RunInput,
# the replay's config file, and the noise estimation from ground truth; the reader of recorded OpenVINS streams
# (openvins_stream.hpp; its run and evaluation are vio_sim/recorded_stream.hpp); the EuRoC/TUM VI ASL reader (euroc.hpp).
add_library(coopnav_datasets STATIC
  src/mrclam.cpp
  src/mrclam_run.cpp
  src/mrclam_config.cpp
  src/mrclam_noise.cpp
  src/noise_fit.cpp
  src/openvins_stream.cpp
  src/euroc.cpp)
target_include_directories(coopnav_datasets PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coopnav_datasets
  PUBLIC coopnav_data coopnav_vio coopnav_estimation coopnav_models coopnav_io Eigen3::Eigen
  PRIVATE coopnav_eval yaml-cpp)
target_compile_options(coopnav_datasets PRIVATE ${COOPNAV_WARNINGS})

# coopnav_mrclam_validation: every algorithm on a run input in this process and the figures of the train / test
# tables (coopnav-mrclam-noise --validate); apart from coopnav_datasets because it needs the protocol layer.
add_library(coopnav_mrclam_validation STATIC src/mrclam_validation.cpp)
target_include_directories(coopnav_mrclam_validation PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coopnav_mrclam_validation PUBLIC coopnav_datasets coopnav_protocol coopnav_eval)
target_compile_options(coopnav_mrclam_validation PRIVATE ${COOPNAV_WARNINGS})
