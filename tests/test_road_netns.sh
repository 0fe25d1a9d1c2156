#!/usr/bin/env bash
# test_road_netns.sh [BUILD]: ROAD_STATE on the bus (docs/roads.md "Lane-relative state"),
# inside a private network namespace (tools/netns.sh; exit 77 = skipped where none can be made;
# LCM udpm with ttl=0):
#   - rtbush-server runs config/scenarios/country_road_80.yaml (the car placed on lane -1 of
#     road 1 at s = 20 m, 80 km/h (config/server.yaml says 90: set back), coasting) for 1 s in
#     realtime, lcm-logger recording;
#   - rtbush-log2csv writes the ROAD_STATE messages as CSV: about 1000 of them (every tick),
#     road "1", lane -1 (driving), t -1.75 m, s from 20 m on; (s, t) equal to VEHICLE_STATE's
#     (x, y) of the same tick to 1e-9 m (the road's first 100 m are the x axis); the chassis
#     1.75 m from each edge of the lane and every tire inside it; rtbush-logsum counts them;
#   - the paper's lane change (a YAML road) publishes none.
set -euo pipefail
DIR=$(cd "$(dirname "$0")/.." && pwd)
RB_DIR=$DIR
. "$DIR/tools/rb_netns_lib.sh"
rb_netns_enter "$0" "${1:-$DIR/build}"
bin() { rb_bin "$BUILD" "$1"; }
SERVER=$(bin rtbush-server) LOGSUM=$(bin rtbush-logsum) LOG2CSV=$BUILD/clients/replay/rtbush-log2csv
command -v lcm-logger >/dev/null ||
    { echo "test_road_netns.sh: lcm-logger not found (Debian: liblcm-bin)" >&2; exit 77; }
URL='udpm://239.255.76.67:7667?ttl=0'
rb_scratch rtbush_road_test
COMMON=(--config config/server.yaml --variant ideal --prefix RS. --set server.initial_speed_kmh=80 --set realtime.cpu=-1
        --set realtime.fifo_priority=0 --no-rt --lcm-url "$URL")

run_logged() { # LOG SCENARIO DURATION
    lcm-logger -q -f --lcm-url="$URL" "$1" 2>"$TMP/logger.err" &
    local L=$!
    pids+=("$L")
    sleep 0.5 # the logger
    "$SERVER" "${COMMON[@]}" --scenario "$2" --mode realtime --duration "$3" \
        2>"$TMP/server.err" || fail "server exit $? ($(tail -3 "$TMP/server.err"))"
    sleep 0.3
    kill -INT "$L"
    wait "$L" || true
}

echo "-- 1 s on the country road: ROAD_STATE every tick"
run_logged "$TMP/road.lcmlog" config/scenarios/country_road_80.yaml 1
mkdir "$TMP/csv"
"$LOG2CSV" "$TMP/road.lcmlog" "$TMP/csv" >"$TMP/log2csv.txt" 2>&1 || fail "rtbush-log2csv failed"
F=$TMP/csv/RS.ROAD_STATE.csv
[ -s "$F" ] || fail "no RS.ROAD_STATE.csv ($(ls "$TMP/csv"))"
python3 - "$F" "$TMP/csv/RS.VEHICLE_STATE.csv" <<'PY' >&2 || fail "ROAD_STATE is not where the car is"
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
n = len(rows)
assert n >= 900, "only %d ROAD_STATE messages in 1 s at 1 kHz" % n
def f(r, k): return float(r[k])
first, last = rows[0], rows[-1]
ids = {bytes(int(r["road_id_%d" % i]) for i in range(32)).rstrip(b"\0") for r in rows}
assert ids == {b"1"}, ids
assert all(int(r["on_road"]) == 1 and int(r["lane"]) == -1 and int(r["lane_type"]) == 1
           for r in rows)
assert all(abs(f(r, "t") + 1.75) < 0.05 and abs(f(r, "left") - 1.75) < 0.05 and
           abs(f(r, "right") - 1.75) < 0.05 and abs(f(r, "heading")) < 0.01 for r in rows)
assert all(f(r, "tire_left_%d" % k) > 0.5 and f(r, "tire_right_%d" % k) > 0.5
           for r in rows for k in range(4))
# road 1 starts at the origin along +x: on its first 100 m, s and t are the chassis' x and y
vs = {r["tick"]: r for r in csv.DictReader(open(sys.argv[2]))}
both = [(r, vs[r["tick"]]) for r in rows if r["tick"] in vs]
assert len(both) >= 900, len(both)
err = max(max(abs(f(r, "s") - f(v, "position_0")), abs(f(r, "t") - f(v, "position_1")))
          for r, v in both)
assert err < 1e-9, err
assert 20 < f(first, "s") < 20.1, f(first, "s")
assert all(int(b["tick"]) > int(a["tick"]) for a, b in zip(rows, rows[1:]))
print("ok: %d ROAD_STATE, s %.2f .. %.2f m, t %.4f m, left %.4f right %.4f m, tire FL left "
      "%.3f m; (s, t) against VEHICLE_STATE's (x, y): %.1e m" %
      (n, f(first, "s"), f(last, "s"), f(last, "t"), f(last, "left"), f(last, "right"),
       f(last, "tire_left_0"), err))
PY
"$LOGSUM" --prefix RS. "$TMP/road.lcmlog" >"$TMP/sum.txt" || fail "rtbush-logsum failed"
grep -Eq ', [0-9]{3,} ROAD_STATE' "$TMP/sum.txt" || fail "logsum: $(head -1 "$TMP/sum.txt")"
echo "ok: $(head -1 "$TMP/sum.txt")"

echo "-- the paper's lane change (a YAML road): no ROAD_STATE"
run_logged "$TMP/paper.lcmlog" config/scenarios/lane_change_90.yaml 0.2
"$LOGSUM" --prefix RS. "$TMP/paper.lcmlog" >"$TMP/sum2.txt" || fail "rtbush-logsum failed"
grep -q ', 0 ROAD_STATE' "$TMP/sum2.txt" || fail "logsum: $(head -1 "$TMP/sum2.txt")"
grep -Eq ' [1-9][0-9]* VEHICLE_STATE' "$TMP/sum2.txt" || fail "logsum: $(head -1 "$TMP/sum2.txt")"
echo "ok: $(head -1 "$TMP/sum2.txt")"
echo "test_road_netns.sh: ok"
