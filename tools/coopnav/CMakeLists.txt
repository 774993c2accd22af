# The `coopnav` front end: one file per sub-command.
file(GLOB COOPNAV_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(coopnav ${COOPNAV_CLI_SOURCES})
target_link_libraries(coopnav PRIVATE coopnav_protocol coopnav_process coopnav_eval coopnav_eval_run coopnav_io coopnav_vio_sim coopnav_rendered_vio coopnav_asl CLI11::CLI11 spdlog::spdlog
  nlohmann_json::nlohmann_json Threads::Threads)
target_compile_options(coopnav PRIVATE ${COOPNAV_WARNINGS})
target_compile_definitions(coopnav PRIVATE COOPNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  COOPNAV_BINARY_DIR="${PROJECT_BINARY_DIR}")
