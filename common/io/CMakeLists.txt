# coopnav_io: configuration (scenario YAML), and later result/log writers.
# Every src/*.cpp is part of the library, so new writers need no edit here.
file(GLOB COOPNAV_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(coopnav_io ${COOPNAV_IO_SOURCES})
target_include_directories(coopnav_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coopnav_io
  PUBLIC coopnav_models nlohmann_json::nlohmann_json
  PRIVATE yaml-cpp spdlog::spdlog)
target_compile_options(coopnav_io PRIVATE ${COOPNAV_WARNINGS})
set_target_properties(coopnav_io PROPERTIES POSITION_INDEPENDENT_CODE ON)
