# coopnav-vio-sim: one simulated robot through the MSCKF; prints RMSE / NEES and the time per frame.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/vio_sim_main.cpp)
  add_executable(coopnav-vio-sim vio_sim_main.cpp)
  target_link_libraries(coopnav-vio-sim PRIVATE coopnav_vio_sim coopnav_vio CLI11::CLI11)
  target_compile_options(coopnav-vio-sim PRIVATE ${COOPNAV_WARNINGS})
endif()
