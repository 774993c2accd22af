# Small executables that are not robots: DDS probe, noise estimation, ...
add_executable(coopnav-dds-probe dds_probe.cpp)
target_link_libraries(coopnav-dds-probe PRIVATE coopnav_transport CLI11::CLI11)
target_compile_options(coopnav-dds-probe PRIVATE ${COOPNAV_WARNINGS})
add_subdirectory(coopnav)
add_subdirectory(vio)
add_subdirectory(mrclam)
