#!/bin/sh
# test_drive_netns.sh SERVER DRIVE MONITOR: rtbush-server in realtime at 1 kHz on the flat road at
# 90 km/h (tests/data/server/flat_90.yaml, zero inputs) over udpm://239.255.76.67:7667?ttl=0
# inside a private network namespace (tools/netns.sh; exit 77 = skipped when none can be made),
# driven headless (SDL_VIDEODRIVER=dummy) by rtbush-drive with SDL's virtual joystick:
#  1. a left steer (--virtual-steer -0.4, raw SDL sign) held for ~2 s: a VEHICLE_STATE snapshot
#     (rtbush-monitor --once --json, taken while rtbush-drive runs) shows the server applying
#     our inputs (input_seq >= 500, the hand-wheel angle that controls.yaml's dead zone,
#     curve and scale give), yaw rate > 0, yaw > 0 and y > 0;
#     rtbush-drive's screenshot at the end is not blank and shows the car (check_bmp.py);
#  2. the same with a right steer (+0.4) on a fresh server: yaw rate < 0, y < 0.
# Needs python3.
set -eu
SERVER=$1 DRIVE=$2 MONITOR=$3
DIR=$(cd "$(dirname "$0")/../.." && pwd)
HERE=$DIR/clients/drive
if [ "${RB_NETNS_STAGE_DRIVE:-}" != inside ]; then
    RB_NETNS_STAGE_DRIVE=inside exec "$DIR/tools/netns.sh" sh "$0" "$SERVER" "$DRIVE" "$MONITOR"
fi
command -v python3 >/dev/null || { echo "python3 not found: skipped"; exit 77; }
URL='udpm://239.255.76.67:7667?ttl=0'
TMP=$(mktemp -d /tmp/rtbush_drive_test.XXXXXX)
SPID= DPID=
cleanup() {
    [ -n "$DPID" ] && kill "$DPID" 2>/dev/null || true
    if [ -n "$SPID" ] && kill -0 "$SPID" 2>/dev/null; then
        "$MONITOR" --lcm-url "$URL" --prefix DRV. --send stop >/dev/null 2>&1 || true
        sleep 0.5
        kill "$SPID" 2>/dev/null || true
    fi
    rm -rf "$TMP"
}
trap cleanup EXIT
export SDL_VIDEODRIVER=dummy SDL_AUDIODRIVER=dummy

run() { # run NAME STEER: one server run driven by the virtual joystick
    name=$1 steer=$2
    "$SERVER" --config "$DIR/config/server.yaml" \
        --scenario "$DIR/tests/data/server/flat_90.yaml" --mode realtime --rate 1000 \
        --lcm-url "$URL" --prefix DRV. --duration 5 \
        --set realtime.cpu=-1 --set realtime.fifo_priority=0 2>"$TMP/server_$name.stderr" &
    SPID=$!
    sleep 0.3
    "$DRIVE" --lcm-url "$URL" --prefix DRV. --virtual-steer "$steer" --duration 2.6 \
        --controls "$HERE/../../config/controls.yaml" --screenshot "$TMP/$name.bmp" 2>"$TMP/drive_$name.stderr" &
    DPID=$!
    sleep 2.0
    "$MONITOR" --lcm-url "$URL" --prefix DRV. --once --json --timeout 3 --span 0.3 >"$TMP/$name.json"
    rc=0
    wait "$DPID" || rc=$?
    DPID=
    cat "$TMP/drive_$name.stderr"
    [ "$rc" -eq 0 ] || { echo "rtbush-drive exit $rc"; exit 1; }
    "$MONITOR" --lcm-url "$URL" --prefix DRV. --send stop
    rc=0
    wait "$SPID" || rc=$?
    SPID=
    [ "$rc" -eq 0 ] || { echo "server exit $rc"; cat "$TMP/server_$name.stderr"; exit 1; }
}

check() { # check NAME SIGN
    python3 - "$TMP/$1.json" "$2" <<'PY'
import json, sys
d = json.load(open(sys.argv[1])); sign = float(sys.argv[2])
v = d["vehicle_state"]
assert v is not None, "no VEHICLE_STATE"
print("speed %.1f km/h, y %.3f m, yaw %.4f rad, yaw rate %.4f rad/s, steering wheel %.3f rad, "
      "input_seq %d" % (v["speed_kmh"], v["position"][1], v["rpy"][2], v["yaw_rate"],
                        v["steering_wheel_angle"], v["input_seq"]))
assert v["input_seq"] >= 500, "server did not apply rtbush-drive's inputs: %r" % v["input_seq"]
# controls.yaml: raw 0.4 past the 0.05 dead zone, curve 1.5, 1.5 rad at full scale
want = sign * 1.5 * ((0.4 - 0.05) / 0.95) ** 1.5
assert abs(v["steering_wheel_angle"] - want) < 0.005, (v["steering_wheel_angle"], want)
assert sign * v["yaw_rate"] > 0.01, "yaw rate %r" % v["yaw_rate"]
assert sign * v["rpy"][2] > 0.01, "yaw %r" % v["rpy"][2]
assert sign * v["position"][1] > 0.05, "y %r" % v["position"][1]
PY
}

# 1. left
run left -0.4
check left 1
echo "ok: a left steer from the virtual joystick turns the car left"
python3 "$HERE/check_bmp.py" "$TMP/left.bmp" 100
echo "ok: the screenshot is not blank and shows the car"
if [ -n "${RB_DRIVE_KEEP_SHOT:-}" ]; then cp "$TMP/left.bmp" "$RB_DRIVE_KEEP_SHOT"; fi

# 2. right
run right 0.4
check right -1
echo "ok: a right steer turns the car right"
