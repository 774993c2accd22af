#!/usr/bin/env bash
# Builds the libFuzzer targets of fuzz/ with clang (-fsanitize=fuzzer,address,undefined) into their own
# build directory and runs each for a bounded time. A crash stops the run with exit 1 and names the input
# that reproduces it; without clang or libFuzzer the script says so and exits 77 (ctest: skipped).
#
#   deploy/fuzz.sh                      # 25 s per target (what `make test` runs, via ctest test fuzz_bounded)
#   deploy/fuzz.sh --time 1800          # the long run: 30 min per target
#   deploy/fuzz.sh --time 600 --targets validation,scenario --build build-fuzz
#   build-fuzz/bin/fuzz_scenario CRASH_FILE     # replays one input (e.g. a crash artifact)
#
# Corpora: BUILD/corpus/<target> (grows from run to run), seeded from the repository: the scenario and
# MRCLAM config files (configs/), one valid message of every IDL type (written by fuzz_validation itself),
# small synthetic MRCLAM files (fuzz/corpus/mrclam). Crash inputs: BUILD/artifacts/.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD="$here/build-fuzz"
TIME=25
TARGETS=validation,scenario,mrclam
JOBS=${JOBS:-2}
while (($#)); do
  case $1 in
    --time) TIME=$2; shift 2 ;;
    --build) BUILD=$2; shift 2 ;;
    --targets) TARGETS=$2; shift 2 ;;
    --jobs) JOBS=$2; shift 2 ;;
    -h|--help) sed -n '2,14p' "$0"; exit 0 ;;
    *) echo "fuzz.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
mkdir -p "$BUILD"
BUILD=$(cd "$BUILD" && pwd)

skip() { echo "SKIP: $*"; exit 77; }
CXX_CLANG=$(command -v clang++ || command -v clang++-14 || true)
[[ -n $CXX_CLANG ]] || skip "clang++ not found (apt-get install clang libclang-rt-14-dev)"
probe="$BUILD/probe"
if ! printf 'extern "C" int LLVMFuzzerTestOneInput(const unsigned char*, unsigned long) { return 0; }\n' |
    "$CXX_CLANG" -fsanitize=fuzzer,address,undefined -x c++ - -o "$probe" >"$BUILD/probe.log" 2>&1; then
  skip "clang cannot link libFuzzer (apt-get install libclang-rt-14-dev): $(tail -1 "$BUILD/probe.log")"
fi

t0=$(date +%s)
if [[ ! -f $BUILD/CMakeCache.txt ]]; then
  CC=$(dirname "$CXX_CLANG")/clang CXX=$CXX_CLANG cmake -S "$here" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release \
    -DCOOPNAV_BUILD_FUZZERS=ON -DCOOPNAV_BUILD_TESTS=OFF -DCOOPNAV_BUILD_BENCHMARKS=OFF >"$BUILD/cmake.log" 2>&1 ||
    { cat "$BUILD/cmake.log"; exit 1; }
fi
IFS=, read -ra targets <<<"$TARGETS"
cmake --build "$BUILD" -j"$JOBS" --target "${targets[@]/#/fuzz_}" >"$BUILD/build.log" 2>&1 ||
  { tail -50 "$BUILD/build.log"; exit 1; }
echo "fuzz: clang build of ${targets[*]} took $(( $(date +%s) - t0 )) s"

mkdir -p "$BUILD/artifacts"
status=0
for t in "${targets[@]}"; do
  bin="$BUILD/bin/fuzz_$t"
  corpus="$BUILD/corpus/$t"
  mkdir -p "$corpus"
  seeds=()
  case $t in
    validation) COOPNAV_FUZZ_WRITE_SEEDS="$BUILD/seeds/validation" "$bin" -runs=0 >/dev/null 2>&1 || true
                seeds=("$BUILD/seeds/validation"); maxlen=4096 ;;
    scenario)   seeds=("$here/configs/scenarios" "$here/configs/mrclam"); maxlen=16384 ;;
    mrclam)     seeds=("$here/fuzz/corpus/mrclam"); maxlen=4096 ;;
    *) echo "fuzz.sh: unknown target '$t'" >&2; exit 2 ;;
  esac
  log="$BUILD/fuzz_$t.log"
  set +e
  "$bin" -max_total_time="$TIME" -timeout=10 -rss_limit_mb=2048 -max_len=$maxlen -print_final_stats=1 \
    -artifact_prefix="$BUILD/artifacts/$t-" "$corpus" "${seeds[@]}" >"$log" 2>&1
  rc=$?
  set -e
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1 || true)
  secs=$(sed -n 's/^Done [0-9]* runs in \([0-9]*\) second.*/\1/p' "$log" | tail -1 || true)
  cov=$( (grep -o 'cov: [0-9]*' "$log" || true) | tail -1 | cut -d' ' -f2)
  n=$(find "$corpus" -type f | wc -l)
  if ((rc == 0)); then
    echo "[figure] fuzz_$t: ${execs:-?} inputs in ${secs:-$TIME} s, 0 crashes, coverage ${cov:-?} edges, corpus $n files"
  else
    status=1
    art=$( (grep -o "Test unit written to [^ ]*" "$log" || true) | tail -1 | cut -d' ' -f5)
    echo "FAIL fuzz_$t (exit $rc): input ${art:-?}; replay: $bin ${art:-CRASH_FILE}"
    grep -m1 -B2 -A25 -E "ERROR: |runtime error|fuzz_$t: |terminate called" "$log" || tail -40 "$log"
  fi
done
exit $status
