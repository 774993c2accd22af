# coopnav_frontend: the visual front end of the VIO (the ov_core feature-tracking role; Zhu et al., ICRA 2021,
# sec. V-B): FAST extraction over a grid, pyramidal KLT tracking, RANSAC on the fundamental matrix, and ORB matching
# across robots. Estimation-free: images in, feature tracks out. The only library that links OpenCV.
find_package(OpenCV REQUIRED COMPONENTS core imgproc features2d video calib3d imgcodecs)
add_library(coopnav_frontend STATIC
  src/camera.cpp
  src/feature_tracker.cpp
  src/cross_matcher.cpp)
target_include_directories(coopnav_frontend PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(coopnav_frontend SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(coopnav_frontend PUBLIC coopnav_vio ${OpenCV_LIBS} Eigen3::Eigen)
target_compile_options(coopnav_frontend PRIVATE ${COOPNAV_WARNINGS})
