# Tests of common/eval.
coopnav_add_gtest(NAME test_eval_metrics
  SOURCES test_metrics.cpp
  LIBS coopnav_eval
  LABELS eval)
coopnav_add_gtest(NAME test_eval_rpe SOURCES test_rpe.cpp LIBS coopnav_eval LABELS eval)
coopnav_add_gtest(NAME test_eval_alignment SOURCES test_alignment.cpp LIBS coopnav_eval LABELS eval)
