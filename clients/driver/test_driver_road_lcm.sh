#!/usr/bin/env bash
# test_driver_road_lcm.sh SERVER DRIVER SRC: rtbush-driver following a lane of an OpenDRIVE road
# (docs/roads.md "Following a lane") as an LCM program against a separate lockstep rtbush-server
# over udpm inside a private network namespace (tools/netns.sh; exit 77 = skipped where none
# can be made). The server runs config/scenarios/country_road_80.yaml started at road 2's
# s = 250 m (the ideal car on lane -1 at 80 km/h); the driver follows lane -1 of
# config/roads/country_road.xodr (from road 1) at 80 km/h to the end of road 2, from where the car
# is, scoring each tire against the lane's edges from ROAD_STATE:
# it passes, with the speed held and every tire inside the lane; the same driver on the paper's
# flat road (no ROAD_STATE) is not scored a pass.
set -u
SERVER=$1 DRIVER=$2 SRC=$3
if [ "${RB_NETNS:-0}" != 1 ]; then exec "$SRC/tools/netns.sh" bash "$0" "$@"; fi
U='udpm://239.255.76.67:7667?ttl=0'
OUT=$(mktemp -d)
SP=
trap '[ -n "$SP" ] && kill "$SP" 2>/dev/null; rm -rf "$OUT"' EXIT
fail() { echo "test_driver_road_lcm.sh: FAIL: $*" >&2; tail -5 "$OUT/server.err" >&2; exit 1; }
COMMON=(--config "$SRC/config/server.yaml" --variant ideal --mode lockstep --no-rt --lcm-url "$U"
        --prefix DRVR. --set server.initial_speed_kmh=80 --duration 60)
# country_road_80.yaml started on road 2 at s = 250 m (the last 150 m: the straight and the
# widening lane; the whole road is test_lane_follow's, in process): 7 s simulated, each tick a
# round trip between the two programs
sed "s|start: {road: \"1\", s: 20,|start: {road: \"2\", s: 250,|; s|\.\./|$SRC/config/|g" \
    "$SRC/config/scenarios/country_road_80.yaml" >"$OUT/late.yaml"
grep -q 'road: "2", s: 250' "$OUT/late.yaml" || fail "the late start was not written"
"$SERVER" "${COMMON[@]}" --scenario "$OUT/late.yaml" 2>"$OUT/server.err" &
SP=$!
"$DRIVER" --lcm-url "$U" --prefix DRVR. --road "$SRC/config/roads/country_road.xodr" --lane -1 \
    --road-id 1 --speed-kmh 80 --timeout-s 120 --json "$OUT/run.json" || fail "driver exit $?"
kill "$SP" 2>/dev/null
wait "$SP" 2>/dev/null
SP=
cat "$OUT/run.json"
python3 - "$OUT/run.json" <<'PY' || fail "the run is not a lane kept at 80 km/h"
import json, sys
r = json.load(open(sys.argv[1]))["result"]
assert r["passed"] and r["completed"], r
assert abs(r["mean_speed_kmh"] - 80) < 1, r["mean_speed_kmh"]
assert 130 < r["distance_m"] < 150, r["distance_m"]
assert 0.5 < r["min_tire_margin_m"] < 1.2, r["min_tire_margin_m"]
print("ok: %.1f m at %.2f km/h, tire margin %.4f m min, lane offset %.4f m max" %
      (r["distance_m"], r["mean_speed_kmh"], r["min_tire_margin_m"], r["max_lane_offset_m"]))
PY
# no OpenDRIVE road on the server: no ROAD_STATE, no pass (the run cut short after 2 s)
"$SERVER" "${COMMON[@]}" --scenario "$SRC/clients/driver/flat_driver.yaml" \
    2>"$OUT/server.err" &
SP=$!
rc=0
"$DRIVER" --lcm-url "$U" --prefix DRVR. --road "$SRC/config/roads/country_road.xodr" \
    --speed-kmh 80 --timeout-s 2 2>"$OUT/flat.err" >/dev/null || rc=$?
[ "$rc" = 1 ] && grep -q "ROAD_STATE" "$OUT/flat.err" || fail "scored without ROAD_STATE ($rc)"
echo "ok: $(grep ROAD_STATE "$OUT/flat.err" | head -1)"
echo "test_driver_road_lcm.sh: ok"
