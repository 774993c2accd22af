# Tests of common/datasets (MRCLAM reader, replay, config, noise estimation). The tests that need the real
# dataset skip with a message when it is absent from the data directory (COOPNAV_DATA_DIR, by default
# <source>/../shared/data; docs/conventions.md, "Data"), and fail under COOPNAV_REQUIRE_DATA=1
# (tests/support/test_data.hpp).
coopnav_add_gtest(NAME test_datasets_mrclam_reader SOURCES test_mrclam_reader.cpp
  LIBS coopnav_datasets LABELS datasets TIMEOUT 120)
coopnav_add_gtest(NAME test_datasets_mrclam_config SOURCES test_mrclam_config.cpp
  LIBS coopnav_datasets LABELS datasets TIMEOUT 120)
coopnav_add_gtest(NAME test_datasets_mrclam_run SOURCES test_mrclam_run.cpp
  LIBS coopnav_datasets coopnav_protocol coopnav_eval LABELS datasets TIMEOUT 300)
coopnav_add_gtest(NAME test_datasets_openvins_stream SOURCES test_openvins_stream.cpp
  LIBS coopnav_datasets coopnav_vio LABELS datasets TIMEOUT 120)
coopnav_add_gtest(NAME test_datasets_noise_fit SOURCES test_noise_fit.cpp
  LIBS coopnav_datasets coopnav_mrclam_validation coopnav_sim coopnav_protocol coopnav_io LABELS datasets TIMEOUT 300)
coopnav_add_gtest(NAME test_datasets_mrclam_recovery SOURCES test_mrclam_recovery.cpp
  LIBS coopnav_datasets coopnav_protocol coopnav_eval LABELS datasets TIMEOUT 300)
coopnav_add_gtest(NAME test_datasets_euroc_reader SOURCES test_euroc_reader.cpp
  LIBS coopnav_datasets LABELS datasets TIMEOUT 120)
