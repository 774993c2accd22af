# Tests of common/eval_run (metrics of a run directory).
coopnav_add_gtest(NAME test_eval_run
  SOURCES test_run_dir.cpp
  LIBS coopnav_eval_run coopnav_io
  LABELS eval TIMEOUT 60)
