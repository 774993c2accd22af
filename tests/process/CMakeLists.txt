coopnav_add_gtest(NAME test_multiprocess SOURCES test_multiprocess.cpp
  LIBS coopnav_process coopnav_protocol coopnav_io LABELS dds multiprocess TIMEOUT 400 LOCK dds)
add_dependencies(test_multiprocess coopnav-agent coopnav-fusion-center coopnav-rogue)
