# Tests mirror the source layout: tests/<area>/ for common/<area>/, plus process-level suites.
# coopnav_add_gtest(NAME name SOURCES a.cpp b.cpp LIBS lib1 lib2 [LABELS l1 l2] [TIMEOUT s] [LOCK r])
# LOCK: a ctest RESOURCE_LOCK. Every test that creates DDS participants takes "dds": two of them at
# once could pick the same private domain and hear each other (and many processes share 2 cores).
function(coopnav_add_gtest)
  cmake_parse_arguments(T "" "NAME;TIMEOUT;LOCK" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  target_compile_options(${T_NAME} PRIVATE ${COOPNAV_WARNINGS})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${T_NAME} PRIVATE
    COOPNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    COOPNAV_BINARY_DIR="${PROJECT_BINARY_DIR}")
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  set(_props TIMEOUT ${T_TIMEOUT} LABELS "${T_LABELS}")
  if(T_LOCK)
    list(APPEND _props RESOURCE_LOCK ${T_LOCK})
  endif()
  gtest_discover_tests(${T_NAME} DISCOVERY_TIMEOUT 60 PROPERTIES ${_props})
endfunction()

file(GLOB _test_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${_test_dirs})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
