# Renderer tests: corner positions (cornerSubPix), FAST recall, 1/depth scale, occlusion, ORB distinctiveness,
# determinism. The simulator-driven ones need <data>/trajectories (skipped with a message when absent).
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc features2d)
coopnav_add_gtest(NAME test_render SOURCES test_render.cpp LIBS coopnav_render opencv_imgproc opencv_features2d
  TIMEOUT 60)
