# coopnav-agent: the robot process.
add_executable(coopnav-agent main.cpp)
target_link_libraries(coopnav-agent PRIVATE coopnav_protocol coopnav_process coopnav_io)
target_compile_options(coopnav-agent PRIVATE ${COOPNAV_WARNINGS})
