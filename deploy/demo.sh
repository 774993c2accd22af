#!/usr/bin/env bash
# make demo: the main job. BUILD dir as $1.
set -euo pipefail
BUILD=${1:-build}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
QOS="$ROOT/configs/qos/profiles.xml"
DOMAIN=$(( 100 + $$ % 100 ))

echo "== coopnav demo: 12 agent-sized DDS processes on this host (profile 'default', domain $DOMAIN) =="
pids=()
for id in $(seq 1 12); do
  "$BUILD/bin/coopnav-dds-probe" --qos "$QOS:default" --id "$id" --team 12 --samples 30 \
    --domain "$DOMAIN" --timeout 60 &
  pids+=($!)
done
fail=0
for p in "${pids[@]}"; do wait "$p" || fail=1; done
exit $fail
