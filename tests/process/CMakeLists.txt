coopnav_add_gtest(NAME test_multiprocess SOURCES test_multiprocess.cpp
  LIBS coopnav_process coopnav_protocol coopnav_io LABELS dds multiprocess TIMEOUT 400 LOCK dds)
add_dependencies(test_multiprocess coopnav-agent coopnav-fusion-center coopnav-rogue)
coopnav_add_gtest(NAME test_fault_plans SOURCES test_fault_plans.cpp
  LIBS coopnav_process coopnav_protocol coopnav_io nlohmann_json::nlohmann_json LABELS dds multiprocess faults TIMEOUT 300 LOCK dds)
add_dependencies(test_fault_plans coopnav coopnav-agent coopnav-fusion-center)
target_compile_definitions(test_fault_plans PRIVATE COOPNAV_EXE="$<TARGET_FILE:coopnav>")
coopnav_add_gtest(NAME test_process_unit SOURCES test_process_unit.cpp LIBS coopnav_process LABELS cli)
coopnav_add_gtest(NAME test_vio_processes SOURCES test_vio_processes.cpp
  LIBS coopnav_process coopnav_protocol coopnav_io coopnav_vio_sim LABELS dds multiprocess faults TIMEOUT 200 LOCK dds)
add_dependencies(test_vio_processes coopnav-agent coopnav-fusion-center)
coopnav_add_gtest(NAME test_graph_processes SOURCES test_graph_processes.cpp
  LIBS coopnav_process coopnav_protocol coopnav_io nlohmann_json::nlohmann_json LABELS dds multiprocess graph TIMEOUT 200 LOCK dds)
add_dependencies(test_graph_processes coopnav-agent)
