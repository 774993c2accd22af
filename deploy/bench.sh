#!/usr/bin/env bash
# make bench: runs every benchmark executable in BUILD/bench and keeps its JSON in BUILD/bench/results.
set -euo pipefail
BUILD=${1:-build}
shopt -s nullglob
benches=("$BUILD"/bench/bench_*)
if ((${#benches[@]} == 0)); then
  echo "coopnav: no benchmark executables were built (BUILD=$BUILD)" >&2
  exit 1
fi
mkdir -p "$BUILD/bench/results"
for b in "${benches[@]}"; do
  [[ -x $b && ! -d $b ]] || continue
  name=$(basename "$b")
  echo "== $name"
  "$b" --benchmark_out="$BUILD/bench/results/$name.json" --benchmark_out_format=json
done
