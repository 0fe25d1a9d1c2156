#!/bin/sh
# server_netns_test.sh SERVER CLIENT: rtbush-server in realtime at 1 kHz for 3 s of simulated time
# over udpm://239.255.76.67:7667?ttl=0 inside a private network namespace (tools/netns.sh; exit
# 77 = skipped when none can be made), driven by server_netns_client (a steering step), which
# checks the yaw-rate sign, the TIMING figures and that no fault was reported.
set -eu
SERVER=$1 CLIENT=$2
DIR=$(cd "$(dirname "$0")/.." && pwd)
if [ "${RB_NETNS_STAGE_SERVER:-}" != inside ]; then
    RB_NETNS_STAGE_SERVER=inside exec "$DIR/tools/netns.sh" sh "$0" "$SERVER" "$CLIENT"
fi
URL='udpm://239.255.76.67:7667?ttl=0'
REPORT=$(mktemp /tmp/rtbush_server_timing.XXXXXX.json)
"$CLIENT" "$URL" 15 &
CPID=$!
sleep 0.2
"$SERVER" --config "$DIR/config/server.yaml" --scenario "$DIR/tests/data/server/flat_90.yaml" \
    --mode realtime --rate 1000 --lcm-url "$URL" --prefix NS. --duration 3 \
    --timing-report "$REPORT" --set realtime.cpu=-1 --set realtime.fifo_priority=0 &
SPID=$!
rc=0
wait "$SPID" || rc=$?
crc=0
wait "$CPID" || crc=$?
echo "server exit $rc, client exit $crc; timing report: $(wc -c <"$REPORT") bytes"
rm -f "$REPORT"
[ "$rc" -eq 0 ] && [ "$crc" -eq 0 ]
