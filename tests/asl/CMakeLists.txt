# Tests of common/asl: the real EuRoC clip (skipped with a message when absent; tests/support/test_data.hpp) and
# small ASL directories written by the test.
coopnav_add_gtest(NAME test_asl_run SOURCES test_asl_run.cpp LIBS coopnav_asl LABELS asl datasets vio TIMEOUT 120)
