# Tests of common/frontend: synthetic images with known truth (synthetic_scene.hpp), and the real EuRoC clip
# (skipped with a message when absent; tests/support/test_data.hpp).
coopnav_add_gtest(NAME test_frontend_tracker SOURCES test_feature_tracker.cpp
  LIBS coopnav_frontend LABELS frontend TIMEOUT 120)
coopnav_add_gtest(NAME test_frontend_cross_matcher SOURCES test_cross_matcher.cpp
  LIBS coopnav_frontend LABELS frontend TIMEOUT 120)
coopnav_add_gtest(NAME test_frontend_euroc SOURCES test_frontend_euroc.cpp
  LIBS coopnav_frontend coopnav_datasets LABELS frontend datasets TIMEOUT 120)
