# The bounded libFuzzer run of `make test`: deploy/fuzz.sh builds fuzz/ with clang into BUILD/fuzz-clang (only
# the libraries the fuzzers need) and runs each target for a fixed number of inputs from a fixed seed, over the
# committed seeds only (configs/, fuzz/corpus/<target>/): the same inputs on every run, no time limit. A crash
# fails the test and names the input; without clang / libFuzzer the test is skipped (exit 77) with the reason.
# Open-ended fuzzing: `make fuzz FUZZ_TIME=1800` (see deploy/fuzz.sh). PROCESSORS 2: it builds with -j2, so
# ctest -j2 runs it alone.
# 10-20 s per target on this 2-core machine when quiet, 2-3 times that under load (inputs/s: validation ~20 000,
# scenario ~1 300, mrclam ~4 000 quiet).
set(COOPNAV_FUZZ_RUNS "validation=300000,scenario=20000,mrclam=60000" CACHE STRING
  "inputs per fuzz target in the ctest test fuzz_bounded (N, or target=N,...)")
set(COOPNAV_FUZZ_SEED 1 CACHE STRING "libFuzzer -seed of the ctest test fuzz_bounded")
add_test(NAME fuzz_bounded
  COMMAND bash ${PROJECT_SOURCE_DIR}/deploy/fuzz.sh --runs ${COOPNAV_FUZZ_RUNS} --seed ${COOPNAV_FUZZ_SEED}
          --build ${PROJECT_BINARY_DIR}/fuzz-clang)
set_tests_properties(fuzz_bounded PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900 LABELS fuzz PROCESSORS 2)
