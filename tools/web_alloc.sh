#!/usr/bin/env bash
# web_alloc.sh BUILD [SECONDS] [slow]: allocations of rtbush-web per WebSocket frame in steady
# state (clients/web/README.md, "Allocations"). In a private network namespace: a realtime server
# at 1 kHz, the bridge under the LD_PRELOAD counter (clients/web/alloc_count.c), two clients that
# read every frame (and with "slow" a third that reads slowly through a 4 KiB buffer); the
# counter is armed after a warm-up, for SECONDS (default 5). Prints the allocations, the frames
# the clients received, their ratio, those made inside libwebsockets and each allocating call
# stack. With RB_ALLOC_MAX=X (ctest test_web_alloc): exit 1 when the bridge made more than X
# allocations per frame, in any thread. Exit 77 for a sanitizer build (the sanitizer owns malloc).
set -euo pipefail
B=${1:?usage: tools/web_alloc.sh BUILD [SECONDS] [slow]}
B=$(cd "$B" && pwd)
DIR=$(cd "$(dirname "$0")/.." && pwd)
if [ "${RB_ALLOC_STAGE:-}" != inside ]; then
    RB_ALLOC_STAGE=inside exec "$DIR/tools/netns.sh" bash "$0" "$@"
fi
if ldd "$B/clients/web/rtbush-web" | grep -q 'lib[at]san'; then
    echo "web_alloc.sh: rtbush-web is a sanitizer build: skipped"
    exit 77
fi
URL='udpm://239.255.76.67:7667?ttl=0'
TMP=$(mktemp -d /tmp/rtbush_alloc.XXXXXX)
SPID= WPID=
stop() {
    for p in $WPID $SPID; do kill "$p" 2>/dev/null || true; done
    wait 2>/dev/null || true
    rm -rf "$TMP"
}
trap stop EXIT
ip link set lo up 2>/dev/null || true
"$B/server/app/rtbush-server" --config "$DIR/config/server.yaml" \
    --scenario "$DIR/tests/data/server/flat_90.yaml" --mode realtime --rate 1000 \
    --lcm-url "$URL" --prefix ALLOC. --duration 60 --set realtime.cpu=-1 \
    --set realtime.fifo_priority=0 2>"$TMP/server.log" &
SPID=$!
LD_PRELOAD="$B/clients/web/librtbush_alloccount.so" "$B/clients/web/rtbush-web" --lcm-url "$URL" \
    --prefix ALLOC. --port 8768 --track "$DIR/config/tracks/iso3888_2.yaml" 2>"$TMP/web.log" &
WPID=$!
sleep 0.7
res=$(python3 "$DIR/clients/web/alloc_clients.py" 8768 "$WPID" "${2:-5}" "${3:-}")
kill -TERM "$WPID"
wait "$WPID" || true
WPID=
n=$(sed -n 's/^alloc_count: \([0-9]*\) allocations in the window/\1/p' "$TMP/web.log")
# the stacks: "alloc_count: stack I: COUNT" then its frames, one a line
lws=$(awk '/^alloc_count: stack/ {c = $4; next} /libwebsockets/ && c {n += c; c = 0} END {print n + 0}' "$TMP/web.log")
grep -A9 '^alloc_count: stack' "$TMP/web.log" | grep -v '^--' || true
python3 - "$res" "$n" "$lws" "${RB_ALLOC_MAX:-}" <<'PY'
import json, sys
r = json.loads(sys.argv[1]); n = int(sys.argv[2]); lws = int(sys.argv[3]); f = sum(r["frames"].values())
print("web_alloc: %d allocations in %.1f s, %d frames received (%s): %.4f per frame; "
      "in libwebsockets %d (%.4f per frame)" % (n, r["seconds"], f, r["frames"], n / max(f, 1),
                                                lws, lws / max(f, 1)))
if sys.argv[4]:
    assert f > 100, "too few frames received: %d" % f
    assert n / f <= float(sys.argv[4]), "%.4f allocations per frame (at most %s), %.4f of them in libwebsockets" % (
        n / f, sys.argv[4], lws / f)
    print("web_alloc: ok")
PY
