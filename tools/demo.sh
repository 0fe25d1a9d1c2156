#!/usr/bin/env bash
# make demo: the real-time server in a private network namespace driving the paper's car through
# the 90 km/h lane change over LCM (tools/demo_server.sh), then the engine on its own: the
# bushing arm with a stabilized explicit table, the car in a batch run, and the refusal of an
# unstable step.
set -euo pipefail
BUILD=${1:-build}
tools/demo_server.sh "$BUILD"
echo
MODEL=config/models/arm_bushing.yaml
echo "== rtbush demo: $MODEL =="
echo
echo "-- 1 kHz ticks with a stabilized explicit table (RKC order 2, stages chosen from the stable-step estimate)"
"$BUILD/rtbush-run" "$MODEL" --duration 2 --table rkc2 --stages auto --substeps 1 --reference
echo
echo "-- the same with the classical order-4 table: substeps chosen from the stable-step estimate"
"$BUILD/rtbush-run" "$MODEL" --duration 2 --table zonneveld_5_3_4 --substeps auto
echo
echo "-- the paper's car, bushing variant, quick lane change at 90 km/h (batch, faster than real time)"
"$BUILD/rtbush-batch" config/scenarios/lane_change_90.yaml --variant bushing \
    --csv "$BUILD/demo_lane_change_90.csv" --summary-json "$BUILD/demo_lane_change_90.json"
echo "(time histories in $BUILD/demo_lane_change_90.csv, peaks in $BUILD/demo_lane_change_90.json)"
echo
echo "-- and what happens when a 1 ms step of the classical table is asked for: refused"
if "$BUILD/rtbush-run" "$MODEL" --duration 2 --table zonneveld_5_3_4 --substeps 1; then
    echo "unexpected: an unstable configuration was accepted" >&2
    exit 1
fi
