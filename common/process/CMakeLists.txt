# coopnav_process: what the agent and fusion-center processes share (CLI, logging, liveliness).
add_library(coopnav_process STATIC src/process.cpp src/launcher.cpp)
target_include_directories(coopnav_process PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coopnav_process PUBLIC coopnav_transport CLI11::CLI11 spdlog::spdlog)
target_compile_options(coopnav_process PRIVATE ${COOPNAV_WARNINGS})
