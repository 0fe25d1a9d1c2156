#!/usr/bin/env bash
# lane_follow_figure.sh [BUILD_DIR]: docs/figures/road_lane_follow.png, the paper's car (ideal)
# driven by rtbush-closedloop along lane -1 of config/roads/country_road.xodr at 80 km/h from
# config/scenarios/country_road_80.yaml (docs/roads.md "Following a lane"): its --trace (the
# ROAD_STATE fields of every tick) drawn by gnuplot (tools/lane_follow.gp): the plan view with
# the lane's edges, a zoom to scale around the smallest tire margin, and t(s) of the CoM and the
# four tire contacts between the edges. Prints the run's result line.
set -euo pipefail
DIR=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${1:-$DIR/build}
CL=$BUILD/server/app/rtbush-closedloop
[ -x "$CL" ] || { echo "lane_follow_figure.sh: $CL not found (build first)" >&2; exit 1; }
TMP=$(mktemp -d /tmp/rtbush_lane_fig.XXXXXX)
trap 'rm -rf "$TMP"' EXIT
cd "$DIR"
"$CL" --scenario config/scenarios/country_road_80.yaml --lane -1 --speed-kmh 80 --variant ideal \
    --trace "$TMP/trace.csv" --json "$TMP/run.json"
# the time of the smallest tire margin (the zoom's centre)
TMIN=$(python3 -c "import csv,sys
rows = list(csv.DictReader(open(sys.argv[1])))
k = ['fl_left','fl_right','fr_left','fr_right','rl_left','rl_right','rr_left','rr_right']
print(min(rows[1:], key=lambda r: min(float(r[c]) for c in k))['t'])" "$TMP/trace.csv")
gnuplot -e "trace='$TMP/trace.csv'; out='$DIR/docs/figures/road_lane_follow.png'; tmin=$TMIN" \
    tools/lane_follow.gp
echo "docs/figures/road_lane_follow.png (smallest margin at t = $TMIN s)"
