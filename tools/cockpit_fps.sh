#!/usr/bin/env bash
# cockpit_fps.sh BUILD [SECONDS] [QUERY]: the cockpit page's frame rate at 1280x720 on the
# software renderer (headless chromium, SwiftShader), measured against a real server and bridge
# in a private network namespace (as test_browser_netns runs them: realtime at 200 Hz on the
# flat road at 90 km/h, the ISO 3888-2 cones, the scenario's road). Prints the JSON line of
# clients/web/cockpit_fps.mjs (fps, frame-interval and frame-callback percentiles, draw calls)
# and the load average: the machine is shared, so compare runs made one after the other.
set -euo pipefail
B=${1:?usage: tools/cockpit_fps.sh BUILD [SECONDS] [QUERY]}
B=$(cd "$B" && pwd)
DIR=$(cd "$(dirname "$0")/.." && pwd)
if [ "${RB_FPS_STAGE:-}" != inside ]; then
    RB_FPS_STAGE=inside exec "$DIR/tools/netns.sh" bash "$0" "$@"
fi
URL='udpm://239.255.76.67:7667?ttl=0'
TMP=$(mktemp -d /tmp/rtbush_fps.XXXXXX)
pids=()
stop() {
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
    wait 2>/dev/null || true
    rm -rf "$TMP"
}
trap stop EXIT INT TERM
ip link set lo up 2>/dev/null || true
"$B/server/app/rtbush-server" --config "$DIR/config/server.yaml" \
    --scenario "$DIR/tests/data/server/flat_90.yaml" --mode realtime --rate 200 \
    --lcm-url "$URL" --prefix FPS. --duration 120 --set input.watchdog_brake=0 \
    --set realtime.cpu=-1 --set realtime.fifo_priority=0 2>"$TMP/server.log" &
pids+=($!)
ROADARG=()
"$B/clients/web/rtbush-web" --help | grep -q -- --scenario &&
    ROADARG=(--scenario "$DIR/tests/data/server/flat_90.yaml")
"$B/clients/web/rtbush-web" --lcm-url "$URL" --prefix FPS. --port 8767 ${RB_WEB_DIR:+--web-dir "$RB_WEB_DIR"} \
    --track "$DIR/config/tracks/iso3888_2.yaml" "${ROADARG[@]}" 2>"$TMP/web.log" &
pids+=($!)
sleep 0.5
HOME="$TMP" node "$DIR/clients/web/cockpit_fps.mjs" http://127.0.0.1:8767/ "${2:-6}" "${3:-?cam=chase&scale=1}"
