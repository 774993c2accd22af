# coopnav-fusion-center: the centralized-mode process.
add_executable(coopnav-fusion-center main.cpp)
target_link_libraries(coopnav-fusion-center PRIVATE coopnav_protocol coopnav_process coopnav_io)
target_compile_options(coopnav-fusion-center PRIVATE ${COOPNAV_WARNINGS})
