#!/bin/bash
# test_replay_lockstep_mrkc2.sh LOCKSTEP_EXE: the server and rtbush-batch's loop agree bitwise
# with the multirate integrator (issue 18, server/engine/mrkc.c). The server takes its table
# from the vehicle file, so the test runs on a copy of config/vehicles/paper_car.yaml whose
# integrator table is mrkc2 (the paper's files stay as they are), with the lane change at
# 90 km/h (bushing variant: mrkc2's fast partition; ideal, which the server also loads, runs as
# rkc2). Run from the source tree.
set -euo pipefail
exe=$1
src=$(pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
sed 's/^  table: rkc2$/  table: mrkc2/' config/vehicles/paper_car.yaml >"$tmp/paper_car_mrkc2.yaml"
grep -q '^  table: mrkc2$' "$tmp/paper_car_mrkc2.yaml" || {
    echo "test_replay_lockstep_mrkc2: the vehicle file's integrator table was not found" >&2
    exit 1
}
sed -e "s#vehicle: ../vehicles/paper_car.yaml#vehicle: $tmp/paper_car_mrkc2.yaml#" \
    -e "s#: \.\./#: $src/config/#" config/scenarios/lane_change_90.yaml >"$tmp/lane_change_90.yaml"
out=$("$exe" --scenario "$tmp/lane_change_90.yaml" --csv config/inputs/lane_change_90.csv \
    --variant bushing --want-raises 0 2>&1) || {
    echo "$out"
    exit 1
}
echo "$out"
# the run must have been the multirate one (3 slow stages, not rkc2's 9)
echo "$out" | grep -q 'stages (batch; the server.s equal bitwise): start 3,' || {
    echo "test_replay_lockstep_mrkc2: not run with mrkc2's slow stages" >&2
    exit 1
}
