#!/usr/bin/env bash
# test_driver_lcm.sh SERVER DRIVER SRC: rtbush-driver as an LCM program against a separate
# rtbush-server (lockstep, ideal variant, 60 km/h) over udpm inside a private network namespace
# (tools/netns.sh; exit 77 = skipped where none can be made): ISO 3888-2 passes, JSON written.
set -u
SERVER=$1 DRIVER=$2 SRC=$3
if [ "${RB_NETNS:-0}" != 1 ]; then exec "$SRC/tools/netns.sh" bash "$0" "$@"; fi
U='udpm://239.255.76.67:7667?ttl=0'
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
"$SERVER" --config "$SRC/config/server.yaml" --scenario "$SRC/clients/driver/flat_driver.yaml" \
    --variant ideal --mode lockstep --no-rt --lcm-url "$U" --prefix DRVT. \
    --set server.initial_speed_kmh=60 --duration 30 2>"$OUT/server.err" &
SP=$!
"$DRIVER" --lcm-url "$U" --prefix DRVT. --track "$SRC/clients/driver/iso3888_2.yaml" \
    --speed-kmh 60 --timeout-s 30 --json "$OUT/run.json"
rc=$?
kill "$SP" 2>/dev/null
wait "$SP" 2>/dev/null
cat "$OUT/run.json" 2>/dev/null
if [ $rc -ne 0 ]; then tail -5 "$OUT/server.err" >&2; exit 1; fi
grep -q '"passed": true' "$OUT/run.json" && grep -q '"cones_hit": 0' "$OUT/run.json"
