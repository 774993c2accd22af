# Tests of the `coopnav` front end (runs the executable).
coopnav_add_gtest(NAME test_cli_mc
  SOURCES test_cli_mc.cpp
  LIBS nlohmann_json::nlohmann_json
  LABELS cli TIMEOUT 120)
add_dependencies(test_cli_mc coopnav)
target_compile_definitions(test_cli_mc PRIVATE COOPNAV_EXE="$<TARGET_FILE:coopnav>")

coopnav_add_gtest(NAME test_cli_run
  SOURCES test_cli_run.cpp
  LIBS nlohmann_json::nlohmann_json
  LABELS cli dds multiprocess TIMEOUT 200 LOCK dds)
add_dependencies(test_cli_run coopnav coopnav-agent coopnav-fusion-center)
target_compile_definitions(test_cli_run PRIVATE COOPNAV_EXE="$<TARGET_FILE:coopnav>")

coopnav_add_gtest(NAME test_cli_vio
  SOURCES test_cli_vio.cpp
  LIBS nlohmann_json::nlohmann_json
  LABELS cli multiprocess TIMEOUT 120)
add_dependencies(test_cli_vio coopnav coopnav-agent coopnav-fusion-center)
target_compile_definitions(test_cli_vio PRIVATE COOPNAV_EXE="$<TARGET_FILE:coopnav>")

coopnav_add_gtest(NAME test_cli_stream
  SOURCES test_cli_stream.cpp
  LIBS nlohmann_json::nlohmann_json
  LABELS cli TIMEOUT 120)
add_dependencies(test_cli_stream coopnav)
target_compile_definitions(test_cli_stream PRIVATE COOPNAV_EXE="$<TARGET_FILE:coopnav>")

coopnav_add_gtest(NAME test_cli_asl
  SOURCES test_cli_asl.cpp
  LIBS nlohmann_json::nlohmann_json
  LABELS cli asl TIMEOUT 120)
add_dependencies(test_cli_asl coopnav)
target_compile_definitions(test_cli_asl PRIVATE COOPNAV_EXE="$<TARGET_FILE:coopnav>")
