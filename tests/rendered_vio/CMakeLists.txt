# Front-end measurements on rendered images (coopnav_rendered_vio), scored against the renderer's truth and the
# simulator's poses; a short MSCKF run on them. Needs <data>/trajectories (skipped with a message when absent).
coopnav_add_gtest(NAME test_rendered_vio SOURCES test_rendered_vio.cpp LIBS coopnav_rendered_vio TIMEOUT 120)
