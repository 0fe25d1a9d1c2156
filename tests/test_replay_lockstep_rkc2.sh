#!/bin/bash
# test_replay_lockstep_rkc2.sh LOCKSTEP_EXE: the server and rtbush-batch's loop agree bitwise
# with the bushing variant on rkc2. Since issue 18 the paper's car runs that variant on mrkc2
# (config/vehicles/paper_car.yaml, integrator.variants; test_replay_lockstep checks it), so this
# test runs on a copy of the vehicle file without the per-variant entry: the bushing variant
# back on the section's table, rkc2 at 9 stages, with the lane change at 90 km/h. Run from the
# source tree.
set -euo pipefail
exe=$1
src=$(pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
sed '/^  variants:$/,/^    bushing: {table: mrkc2}$/d' config/vehicles/paper_car.yaml \
    >"$tmp/paper_car_rkc2.yaml"
if grep -q 'mrkc2}' "$tmp/paper_car_rkc2.yaml" || cmp -s config/vehicles/paper_car.yaml \
    "$tmp/paper_car_rkc2.yaml"; then
    echo "test_replay_lockstep_rkc2: the vehicle file's per-variant integrator was not found" >&2
    exit 1
fi
sed -e "s#vehicle: ../vehicles/paper_car.yaml#vehicle: $tmp/paper_car_rkc2.yaml#" \
    -e "s#: \.\./#: $src/config/#" config/scenarios/lane_change_90.yaml >"$tmp/lane_change_90.yaml"
out=$("$exe" --scenario "$tmp/lane_change_90.yaml" --csv config/inputs/lane_change_90.csv \
    --variant bushing --want-raises 0 --want-table rkc2 2>&1) || {
    echo "$out"
    exit 1
}
echo "$out"
# the run must have been rkc2's (9 stages, not mrkc2's 3 slow ones)
echo "$out" | grep -q 'stages (batch; the server.s equal bitwise): start 9,' || {
    echo "test_replay_lockstep_rkc2: not run with rkc2's stages" >&2
    exit 1
}
