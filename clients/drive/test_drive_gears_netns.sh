#!/bin/sh
# test_drive_gears_netns.sh SERVER DRIVE MONITOR LOG2CSV: rtbush-drive's powertrain keys on the
# bus. rtbush-server in realtime at 1 kHz runs the paper's car with the default powertrain at
# 30 km/h (tests/data/server/powertrain_30.yaml) over udpm://239.255.76.67:7667?ttl=0 inside a
# private network namespace (tools/netns.sh; exit 77 = skipped when none can be made);
# rtbush-drive, headless (SDL_VIDEODRIVER=dummy), no joystick, gets its keys pushed into SDL's
# event queue (--keys): gear up (e) twice, the clutch pedal (c) held 0.5 s, gear down (d), then
# automatic drive (a). lcm-logger records DRIVER_INPUT and VEHICLE_STATE; check_gears.py checks
# that DRIVER_INPUT carries the gear sequence 1, 2, 3, 2, 100 and the clutch 1 exactly while the
# key was held, and that VEHICLE_STATE's engaged gear follows (through the shift's neutral) with
# the clutch's engagement 0 while the pedal was down.
# Needs python3 and lcm-logger.
set -eu
SERVER=$1 DRIVE=$2 MONITOR=$3 LOG2CSV=$4
DIR=$(cd "$(dirname "$0")/../.." && pwd)
HERE=$DIR/clients/drive
if [ "${RB_NETNS_STAGE_GEARS:-}" != inside ]; then
    RB_NETNS_STAGE_GEARS=inside exec "$DIR/tools/netns.sh" sh "$0" "$SERVER" "$DRIVE" "$MONITOR" \
        "$LOG2CSV"
fi
command -v python3 >/dev/null || { echo "python3 not found: skipped"; exit 77; }
command -v lcm-logger >/dev/null || { echo "lcm-logger not found (Debian: liblcm-bin)"; exit 77; }
URL='udpm://239.255.76.67:7667?ttl=0'
TMP=$(mktemp -d /tmp/rtbush_gears_test.XXXXXX)
SPID= LPID=
cleanup() {
    [ -n "$LPID" ] && kill "$LPID" 2>/dev/null || true
    if [ -n "$SPID" ] && kill -0 "$SPID" 2>/dev/null; then
        "$MONITOR" --lcm-url "$URL" --prefix GRS. --send stop >/dev/null 2>&1 || true
        sleep 0.5
        kill "$SPID" 2>/dev/null || true
    fi
    rm -rf "$TMP"
}
trap cleanup EXIT
export SDL_VIDEODRIVER=dummy SDL_AUDIODRIVER=dummy

"$SERVER" --config "$DIR/config/server.yaml" \
    --scenario "$DIR/tests/data/server/powertrain_30.yaml" --mode realtime --rate 1000 \
    --lcm-url "$URL" --prefix GRS. --duration 8 \
    --set realtime.cpu=-1 --set realtime.fifo_priority=0 2>"$TMP/server.stderr" &
SPID=$!
lcm-logger -q -f --lcm-url="$URL" -c 'GRS\.(DRIVER_INPUT|VEHICLE_STATE)' "$TMP/gears.lcmlog" \
    2>"$TMP/logger.stderr" &
LPID=$!
sleep 0.5
rc=0
"$DRIVE" --lcm-url "$URL" --prefix GRS. --controls "$DIR/config/controls.yaml" \
    --keys 'e@0.6-0.7,e@1.4-1.5,c@2.2-2.7,d@3.2-3.3,a@4.2-4.3' --wall-time 5.2 \
    2>"$TMP/drive.stderr" || rc=$?
cat "$TMP/drive.stderr"
[ "$rc" -eq 0 ] || { echo "rtbush-drive --keys exit $rc"; exit 1; }
sleep 0.2
kill -INT "$LPID"; wait "$LPID" || true
LPID=
"$MONITOR" --lcm-url "$URL" --prefix GRS. --send stop
rc=0
wait "$SPID" || rc=$?
SPID=
[ "$rc" -eq 0 ] || { echo "server exit $rc"; cat "$TMP/server.stderr"; exit 1; }
"$LOG2CSV" "$TMP/gears.lcmlog" "$TMP/gears" >"$TMP/l2c.out" || { cat "$TMP/l2c.out"; exit 1; }
# the clutch's hold as the drive really pushed it (a loaded machine pushes events late)
held=$(awk '/key c down at/ {d = $(NF-1)} /key c up at/ {u = $(NF-1)} END {print u - d}' \
    "$TMP/drive.stderr")
python3 "$HERE/check_gears.py" "$TMP/gears/GRS.DRIVER_INPUT.csv" \
    "$TMP/gears/GRS.VEHICLE_STATE.csv" "$held" || exit 1
echo "ok: the gear and clutch keys reach the server and the engaged gear follows"
