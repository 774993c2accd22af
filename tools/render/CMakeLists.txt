# coopnav-render: PNG frames of a simulated robot with per-point truth (CSV), and the time per frame.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs)
add_executable(coopnav-render render_main.cpp)
target_link_libraries(coopnav-render PRIVATE coopnav_render opencv_imgcodecs CLI11::CLI11)
target_compile_options(coopnav-render PRIVATE ${COOPNAV_WARNINGS})
