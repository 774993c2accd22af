#!/usr/bin/env bash
# Builds the libFuzzer targets of fuzz/ with clang (-fsanitize=fuzzer,address,undefined) into their own
# build directory and runs each, either deterministically (--runs N --seed S: the same inputs every time, from
# the committed seeds only) or for a time (open-ended). A crash stops the run with exit 1 and names the input
# that reproduces it; without clang or libFuzzer the script says so and exits 77 (ctest: skipped).
#
#   deploy/fuzz.sh --runs 20000 --seed 1    # deterministic: 20000 inputs per target from libFuzzer seed 1
#   deploy/fuzz.sh --runs validation=N,scenario=N,mrclam=N --seed 1   # per target (ctest test fuzz_bounded)
#   deploy/fuzz.sh --time 1800              # open-ended, 30 min per target (`make fuzz FUZZ_TIME=1800`)
#   deploy/fuzz.sh --time 600 --targets validation,scenario --build build-fuzz
#   build-fuzz/bin/fuzz_scenario CRASH_FILE     # replays one input (e.g. a crash artifact)
#
# Seeds, all committed: the scenario and MRCLAM config files (configs/), one valid message of every IDL type
# (written by fuzz_validation itself), and fuzz/corpus/<target>/ (small synthetic MRCLAM files; every input that
# ever crashed a target). A crash found here goes into fuzz/corpus/<target>/ and gets a regression test
# (tests/io/test_fuzz_regressions.cpp), so the deterministic run replays it for good.
# Working corpora: with --time BUILD/corpus/<target> (grows from run to run); with --runs a fresh directory each
# time (what an earlier run found must not change this one). Crash inputs: BUILD/artifacts/.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD="$here/build-fuzz"
TIME=
RUNS=
SEED=1
TARGETS=validation,scenario,mrclam
JOBS=${JOBS:-2}
while (($#)); do
  case $1 in
    --time) TIME=$2; shift 2 ;;
    --runs) RUNS=$2; shift 2 ;;
    --seed) SEED=$2; shift 2 ;;
    --build) BUILD=$2; shift 2 ;;
    --targets) TARGETS=$2; shift 2 ;;
    --jobs) JOBS=$2; shift 2 ;;
    -h|--help) sed -n '2,19p' "$0"; exit 0 ;;
    *) echo "fuzz.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
if [[ -n $TIME && -n $RUNS ]] || [[ -z $TIME && -z $RUNS ]]; then
  echo "fuzz.sh: give either --runs N (deterministic, with --seed S) or --time SECONDS (open-ended)" >&2
  exit 2
fi
mkdir -p "$BUILD"
BUILD=$(cd "$BUILD" && pwd)

skip() { echo "SKIP: $*"; exit 77; }
# The --runs count of target $1: --runs N, or --runs t1=N1,t2=N2,...
runs_of() {
  local item items
  if [[ $RUNS != *=* ]]; then echo "$RUNS"; return 0; fi
  IFS=, read -ra items <<<"$RUNS"
  for item in "${items[@]}"; do
    if [[ ${item%%=*} == "$1" ]]; then echo "${item#*=}"; return 0; fi
  done
  echo "fuzz.sh: --runs $RUNS gives no count for target $1" >&2
  return 1
}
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
norandom=()
if [[ -n $RUNS ]]; then
  if setarch "$(uname -m)" -R true 2>/dev/null; then
    norandom=(setarch "$(uname -m)" -R)
  else
    echo "fuzz.sh: WARNING: setarch -R (no address-space randomization) does not work here: the --runs run is not reproducible"
  fi
fi
status=0
for t in "${targets[@]}"; do
  bin="$BUILD/bin/fuzz_$t"
  if [[ -n $RUNS ]]; then
    corpus="$BUILD/bounded/$t"
    rm -rf "$corpus"
  else
    corpus="$BUILD/corpus/$t"
  fi
  mkdir -p "$corpus"
  seeds=()
  case $t in
    validation) COOPNAV_FUZZ_WRITE_SEEDS="$BUILD/seeds/validation" "$bin" -runs=0 >/dev/null 2>&1 || true
                seeds=("$BUILD/seeds/validation"); maxlen=4096 ;;
    scenario)   seeds=("$here/configs/scenarios" "$here/configs/mrclam"); maxlen=16384 ;;
    mrclam)     maxlen=4096 ;;
    *) echo "fuzz.sh: unknown target '$t'" >&2; exit 2 ;;
  esac
  if [[ -d $here/fuzz/corpus/$t ]]; then seeds+=("$here/fuzz/corpus/$t"); fi
  prefix=()
  if [[ -n $RUNS ]]; then
    # Deterministic: fixed seed and count, no time limit, no corpus reload. Measured here: the same seed still
    # gave different corpora from run to run until address-space randomization was off (setarch -R: coverage
    # depends on addresses) and comparison tracing too (-use_cmp=0: the compared values feed the mutations).
    n_runs=$(runs_of "$t") || exit 2
    budget=(-runs="$n_runs" -seed="$SEED" -reload=0 -use_cmp=0)
    prefix=("${norandom[@]}")
  else
    budget=(-max_total_time="$TIME")
  fi
  log="$BUILD/fuzz_$t.log"
  set +e
  "${prefix[@]}" "$bin" "${budget[@]}" -timeout=30 -rss_limit_mb=2048 -max_len=$maxlen -print_final_stats=1 \
    -artifact_prefix="$BUILD/artifacts/$t-" "$corpus" "${seeds[@]}" >"$log" 2>&1
  rc=$?
  set -e
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1 || true)
  secs=$(sed -n 's/^Done [0-9]* runs in \([0-9]*\) second.*/\1/p' "$log" | tail -1 || true)
  ft=$( (grep -o 'ft: [0-9]*' "$log" || true) | tail -1 | cut -d' ' -f2)
  cov=$( (grep -o 'cov: [0-9]*' "$log" || true) | tail -1 | cut -d' ' -f2)
  n=$(find "$corpus" -type f | wc -l)
  # File names are the SHA-1 of their contents: one digest of the sorted names identifies the corpus.
  digest=$(find "$corpus" -type f -printf '%f\n' | sort | sha1sum | cut -c1-12)
  if ((rc == 0)); then
    echo "[figure] fuzz_$t: ${execs:-?} inputs in ${secs:-?} s${RUNS:+ (seed $SEED)}, 0 crashes, coverage ${cov:-?} edges, ${ft:-?} features, corpus $n files (digest $digest)"
  else
    status=1
    art=$( (grep -o "Test unit written to [^ ]*" "$log" || true) | tail -1 | cut -d' ' -f5)
    echo "FAIL fuzz_$t (exit $rc): input ${art:-?}; replay: $bin ${art:-CRASH_FILE}"
    grep -m1 -B2 -A25 -E "ERROR: |runtime error|fuzz_$t: |terminate called" "$log" || tail -40 "$log"
  fi
done
exit $status
