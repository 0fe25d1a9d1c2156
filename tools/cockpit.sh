#!/usr/bin/env bash
# cockpit.sh BUILD: the browser cockpit inside a private network namespace (tools/netns.sh): a
# realtime rtbush-server at 1 kHz on the flat road at 90 km/h (prefix CAR1., LCM at ttl=0), the
# bridge rtbush-web with --allow-input and the ISO 3888-2 cones, and the page in headless chromium
# (SwiftShader), which saves what it shows to BUILD/cockpit/cockpit.png every 2 s. Prints the URL.
# The page draws the scenario's road, or COCKPIT_ROAD (an .xodr or a road .yaml) when set.
# Stops after COCKPIT_SECONDS (default 0: at Ctrl-C). The namespace's 127.0.0.1 is its own: to
# drive from a browser on your desktop run server and bridge without a namespace (README,
# "The browser cockpit").
set -euo pipefail
B=${1:?usage: tools/cockpit.sh BUILD}
B=$(cd "$B" && pwd)
DIR=$(cd "$(dirname "$0")/.." && pwd)
if [ "${RB_COCKPIT_STAGE:-}" != inside ]; then
    RB_COCKPIT_STAGE=inside exec "$DIR/tools/netns.sh" bash "$0" "$B"
fi
URL='udpm://239.255.76.67:7667?ttl=0'
SECONDS_MAX=${COCKPIT_SECONDS:-0}
OUT="$B/cockpit"
mkdir -p "$OUT"
pids=()
stop() {
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
    wait 2>/dev/null || true
}
trap stop EXIT INT TERM
ip link set lo up 2>/dev/null || true
"$B/server/app/rtbush-server" --config "$DIR/config/server.yaml" \
    --scenario "$DIR/tests/data/server/flat_90.yaml" --mode realtime --rate 1000 \
    --lcm-url "$URL" --prefix CAR1. --set realtime.cpu=-1 --set realtime.fifo_priority=0 \
    2>"$OUT/server.log" &
pids+=($!)
"$B/clients/web/rtbush-web" --lcm-url "$URL" --prefix CAR1. --port 8765 --allow-input \
    --track "$DIR/config/tracks/iso3888_2.yaml" \
    ${COCKPIT_ROAD:+--road "$COCKPIT_ROAD"} --scenario "$DIR/tests/data/server/flat_90.yaml" \
    2>"$OUT/web.log" &
pids+=($!)
sleep 0.5
echo "cockpit: http://127.0.0.1:8765/ (inside the namespace; logs and screenshots in $OUT)"
if command -v node >/dev/null && [ -x /usr/bin/chromium ] &&
    [ -d "$DIR/clients/web/app/node_modules/playwright-core" ] && [ -f "$B/web/cockpit.js" ]; then
    HOME="$OUT" node "$DIR/clients/web/cockpit_view.mjs" http://127.0.0.1:8765/ "$OUT" &
    pids+=($!)
    echo "cockpit: the page runs in headless chromium: $OUT/cockpit.png, refreshed every 2 s"
else
    echo "cockpit: no headless page (needs node, /usr/bin/chromium, make web-deps and the built app)"
fi
if [ "$SECONDS_MAX" != 0 ]; then sleep "$SECONDS_MAX"; else
    echo "cockpit: Ctrl-C stops it"
    while kill -0 "${pids[0]}" 2>/dev/null; do sleep 1; done
fi
