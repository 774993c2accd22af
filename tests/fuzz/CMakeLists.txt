# The bounded libFuzzer run of `make test`: deploy/fuzz.sh builds fuzz/ with clang into BUILD/fuzz-clang (only
# the libraries the fuzzers need) and runs each target for FUZZ_SECONDS. A crash fails the test and names the
# input; without clang / libFuzzer the test is skipped (exit 77) with the reason. The long run:
# `make fuzz FUZZ_TIME=1800` (see deploy/fuzz.sh). PROCESSORS 2: it builds with -j2, so ctest -j2 runs it alone.
set(COOPNAV_FUZZ_SECONDS 20 CACHE STRING "seconds per fuzz target in the ctest test fuzz_bounded")
add_test(NAME fuzz_bounded
  COMMAND bash ${PROJECT_SOURCE_DIR}/deploy/fuzz.sh --time ${COOPNAV_FUZZ_SECONDS} --build ${PROJECT_BINARY_DIR}/fuzz-clang)
set_tests_properties(fuzz_bounded PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900 LABELS fuzz PROCESSORS 2)
