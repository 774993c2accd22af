#!/usr/bin/env bash
# make demo: the paper's 3-robot study (Kia et al. 2016, Fig. 3 scenario) with one process per robot
# over Fast DDS: IMDCL, then the centralized filter through the fusion center, then covariance
# intersection, on the same scenario and seed; a table of RMSE, ANEES and traffic; plots in the run dir.
# Then the Monte Carlo view of the same study (50 runs in-process).
set -euo pipefail
BUILD=${1:-build}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
STAMP=$(date +%Y%m%d_%H%M%S)
OUT="$ROOT/runs/demo_$STAMP"
echo "== coopnav demo: Kia et al. Fig. 3 study, 3 agent processes over Fast DDS (results in $OUT)"
"$BUILD/bin/coopnav" run "$ROOT/configs/scenarios/kia_fig3.yaml" --algorithms imdcl,centralized,ci --out "$OUT/dds"
echo "== the same study, 50 Monte Carlo runs in-process, every algorithm"
"$BUILD/bin/coopnav" mc "$ROOT/configs/scenarios/kia_fig3.yaml" --runs 50 --out "$OUT/mc"
