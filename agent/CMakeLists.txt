# coopnav-agent: the robot process.
add_executable(coopnav-agent main.cpp result_files.cpp)
target_link_libraries(coopnav-agent PRIVATE coopnav_protocol coopnav_process coopnav_io coopnav_vio_sim)
target_compile_options(coopnav-agent PRIVATE ${COOPNAV_WARNINGS})
