# coopnav_render: 8-bit grey images of the VIO simulator's map (textured disks, one per map point, through the
# camera model of coopnav_vio) with per-point truth (pixel, depth, occlusion), for testing visual front ends.
# OpenCV (cv::Mat in the interface) reaches only the users of this library.
find_package(OpenCV 4 REQUIRED COMPONENTS core)
add_library(coopnav_render
  src/renderer.cpp
  src/sim_render.cpp)
target_include_directories(coopnav_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coopnav_render PUBLIC coopnav_vio_sim coopnav_vio coopnav_models opencv_core Eigen3::Eigen)
target_compile_options(coopnav_render PRIVATE ${COOPNAV_WARNINGS})
set_target_properties(coopnav_render PROPERTIES POSITION_INDEPENDENT_CODE ON)
