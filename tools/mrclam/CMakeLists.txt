# coopnav-mrclam-noise: noise of an MRCLAM dataset from its ground truth -> configs/mrclam/*.yaml
add_executable(coopnav-mrclam-noise mrclam_noise.cpp)
target_link_libraries(coopnav-mrclam-noise PRIVATE coopnav_datasets coopnav_mrclam_validation CLI11::CLI11)
target_compile_options(coopnav-mrclam-noise PRIVATE ${COOPNAV_WARNINGS})
