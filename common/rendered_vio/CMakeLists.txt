# coopnav_rendered_vio: simulated robots measured through the visual front end instead of ideally: every frame of
# the VIO simulator rendered (coopnav_render), tracked (coopnav_frontend: FAST, KLT, RANSAC) and, for teams, matched
# across robots (ORB) into team-wide feature ids; plus the scores of tracks and matches against the renderer's truth.
# Above render, frontend and vio_sim; used by `coopnav mc` for `simulation: measurements: rendered`.
add_library(coopnav_rendered_vio STATIC
  src/rendered_measurements.cpp
  src/scoring.cpp)
target_include_directories(coopnav_rendered_vio PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coopnav_rendered_vio PUBLIC coopnav_render coopnav_frontend coopnav_vio_sim coopnav_io Eigen3::Eigen)
target_compile_options(coopnav_rendered_vio PRIVATE ${COOPNAV_WARNINGS})
