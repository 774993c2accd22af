#!/usr/bin/env bash
# make bench: runs every benchmark executable BUILD/bin/bench_* (built from bench/), keeps its JSON in
# BUILD/bench/results/<name>.json, then prints the fitted growth exponents (bench/fit_exponents.py).
# Extra arguments after BUILD go to every benchmark (e.g. --benchmark_filter=Imdcl).
set -euo pipefail
BUILD=${1:-build}
shift || true
shopt -s nullglob
benches=("$BUILD"/bin/bench_*)
if ((${#benches[@]} == 0)); then
  echo "coopnav: no benchmark executables were built (BUILD=$BUILD; configure with COOPNAV_BUILD_BENCHMARKS=ON)" >&2
  exit 1
fi
mkdir -p "$BUILD/bench/results"
echo "== machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), load: $(cut -d' ' -f1-3 /proc/loadavg)"
for b in "${benches[@]}"; do
  [[ -x $b && ! -d $b ]] || continue
  name=$(basename "$b")
  echo "== $name"
  "$b" --benchmark_out="$BUILD/bench/results/$name.json" --benchmark_out_format=json "$@"
done
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
python3 "$here/bench/fit_exponents.py" "$BUILD"/bench/results/*.json
