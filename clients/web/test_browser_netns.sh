#!/bin/sh
# test_browser_netns.sh SERVER WEB MONITOR LOG2CSV BUILD ROAD: the cockpit page in Debian's headless
# chromium (playwright-core, test_browser.mjs) against rtbush-web and a real rtbush-server
# (realtime at 200 Hz, to leave the software renderer some CPU; the flat road at 90 km/h, no
# watchdog brake so that it keeps its speed until the page drives) inside a private network namespace, LCM at ttl=0:
#   with --allow-input: the page connects; the speed it shows equals VEHICLE_STATE's (the LCM
#   log, at the sim time shown, within the 0.1 km/h shown: check_browser.py); the chase view
#   shows road, car and sky (the canvas's pixels; BUILD/web-test/cockpit_chase.png kept); the
#   frame rate at 1280x720 is printed; the arrows and a fake gamepad turn the car left and right
#   (yaw rate sign);
#   without --allow-input: the page's input is refused, counted and shown; the server applies
#   none.
#   The roads drawn: the first bridge draws the scenario's road (--scenario: the flat YAML road at
#   z0 = -0.4904, checked under the car); the second the OpenDRIVE country road (--road), whose
#   built geometry must pass through the points ROAD (rtbush-road --st) gives at five (s, t) in
#   its driving lanes (curves, a paramPoly3, 12 m of elevation, superelevation) and one beyond
#   the shoulder, with their lane types.
# Exit 77 (skipped, with the reason) without node, chromium, the npm packages or the built app.
set -eu
SERVER=$1 WEB=$2 MONITOR=$3 LOG2CSV=$4 BUILD=$5 ROAD=$6
HERE=$(cd "$(dirname "$0")" && pwd)
DIR=$(cd "$HERE/../.." && pwd)
command -v node >/dev/null || { echo "node not found (Debian: nodejs): skipped"; exit 77; }
CHROMIUM=${RB_CHROMIUM:-/usr/bin/chromium}
[ -x "$CHROMIUM" ] || { echo "$CHROMIUM not found (Debian: chromium; make deps): skipped"; exit 77; }
[ -d "$HERE/app/node_modules/playwright-core" ] ||
    { echo "clients/web/app/node_modules missing (make web-deps runs npm ci): skipped"; exit 77; }
[ -f "$BUILD/web/cockpit.js" ] || { echo "$BUILD/web/cockpit.js not built (no node_modules at configure time: re-run cmake): skipped"; exit 77; }
command -v lcm-logger >/dev/null || { echo "lcm-logger not found (Debian: liblcm-bin): skipped"; exit 77; }
if [ "${RB_NETNS_STAGE_BROWSER:-}" != inside ]; then
    RB_NETNS_STAGE_BROWSER=inside exec "$DIR/tools/netns.sh" sh "$0" "$@"
fi
URL='udpm://239.255.76.67:7667?ttl=0'
TMP=$(mktemp -d /tmp/rtbush_browser_test.XXXXXX)
OUT="$BUILD/web-test"
mkdir -p "$OUT"
SPID= W1= W2= LPID=
cleanup() {
    for p in $W1 $W2 $LPID; do kill "$p" 2>/dev/null || true; done
    if [ -n "$SPID" ] && kill -0 "$SPID" 2>/dev/null; then
        "$MONITOR" --lcm-url "$URL" --prefix COCK. --send stop >/dev/null 2>&1 || true
        sleep 0.3
        kill "$SPID" 2>/dev/null || true
    fi
    rm -rf "$TMP"
}
trap cleanup EXIT
ip link set lo up 2>/dev/null || true
export HOME="$TMP" # chromium's profile and crash dirs
"$SERVER" --config "$DIR/config/server.yaml" --scenario "$DIR/tests/data/server/flat_90.yaml" \
    --mode realtime --rate 200 --lcm-url "$URL" --prefix COCK. --duration 60 --set input.watchdog_brake=0 \
    --set realtime.cpu=-1 --set realtime.fifo_priority=0 2>"$TMP/server.stderr" &
SPID=$!
lcm-logger -q -f --lcm-url="$URL" -c 'COCK\.VEHICLE_STATE' "$TMP/vs.lcmlog" 2>"$TMP/logger.stderr" &
LPID=$!
"$WEB" --lcm-url "$URL" --prefix COCK. --port 8765 --allow-input \
    --track "$DIR/config/tracks/iso3888_2.yaml" --scenario "$DIR/tests/data/server/flat_90.yaml" \
    2>"$TMP/web1.stderr" &
W1=$!
"$WEB" --lcm-url "$URL" --prefix COCK. --port 8766 --road "$DIR/config/roads/country_road.xodr" \
    2>"$TMP/web2.stderr" &
W2=$!
# the reference points of the country road (the road library's own answer)
pts=
for st in "1 50 -1.75" "1 200 1.75" "1 380 -1.75" "2 100 -1.75" "2 250 1.75" "1 200 -6.5"; do
    # shellcheck disable=SC2086
    p=$("$ROAD" "$DIR/config/roads/country_road.xodr" --st $st | tr -d ' \n')
    pts="$pts${pts:+,}$p"
done
export RB_ROAD_POINTS="[$pts]"
sleep 0.5
rc=0
node "$HERE/test_browser.mjs" http://127.0.0.1:8765/ input "$OUT" >"$TMP/input.out" || rc=1
cat "$TMP/input.out"
if [ $rc -eq 0 ]; then
    node "$HERE/test_browser.mjs" http://127.0.0.1:8766/ refuse "$OUT" >"$TMP/refuse.out" || rc=1
    cat "$TMP/refuse.out"
fi
kill -INT "$LPID"; wait "$LPID" || true
LPID=
kill -TERM "$W1" "$W2"; wait "$W1" || true; wait "$W2" || true
W1= W2=
cat "$TMP/web1.stderr" "$TMP/web2.stderr"
if [ $rc -eq 0 ]; then
    "$LOG2CSV" "$TMP/vs.lcmlog" "$TMP/csv" >/dev/null || { echo "rtbush-log2csv failed"; exit 1; }
    python3 "$HERE/check_browser.py" "$TMP/input.out" "$TMP/csv/COCK.VEHICLE_STATE.csv" || rc=1
fi
[ $rc -eq 0 ] || tail -5 "$TMP/server.stderr"
exit $rc
