#!/bin/sh
# test_drive_netns.sh SERVER DRIVE MONITOR [LOG2CSV]: rtbush-server in realtime at 1 kHz on the
# flat road at 90 km/h (tests/data/server/flat_90.yaml, zero inputs) over udpm://239.255.76.67:7667?ttl=0
# inside a private network namespace (tools/netns.sh; exit 77 = skipped when none can be made),
# driven headless (SDL_VIDEODRIVER=dummy) by rtbush-drive with SDL's virtual joystick:
#  1. a left steer (--virtual-steer -0.4, raw SDL sign) held for ~2 s: a VEHICLE_STATE snapshot
#     (rtbush-monitor --once --json, taken while rtbush-drive runs) shows the server applying
#     our inputs (input_seq >= 500, the hand-wheel angle that controls.yaml's dead zone,
#     curve and scale give), yaw rate > 0, yaw > 0 and y > 0;
#     rtbush-drive's screenshot at the end is not blank and shows the car (check_bmp.py) and
#     the status light lit (green, or red/yellow on a loaded machine: not grey); then a
#     server and rtbush-drive with the default prefix (CAR1.): the light lit there too;
#  2. the same with a right steer (+0.4) on a fresh server: yaw rate < 0, y < 0;
#     during each, tests/lcm_poison.py sends malformed SIM_STATUS and BUSHING_LOADS (a string
#     length of -1): rtbush-drive must ignore them and exit 0;
#  3. with LOG2CSV (rtbush-log2csv) and lcm-logger: the keyboard, no joystick: --keys
#     left@0.6-1.1 pushes the left arrow's key events into SDL's queue; the logged DRIVER_INPUT
#     rises at controls.yaml's steer_rate, returns to centre with its return_time, smoothly,
#     and the car turns left (check_keys.py).
# Needs python3.
set -eu
SERVER=$1 DRIVE=$2 MONITOR=$3 LOG2CSV=${4:-}
DIR=$(cd "$(dirname "$0")/../.." && pwd)
HERE=$DIR/clients/drive
if [ "${RB_NETNS_STAGE_DRIVE:-}" != inside ]; then
    RB_NETNS_STAGE_DRIVE=inside exec "$DIR/tools/netns.sh" sh "$0" "$SERVER" "$DRIVE" "$MONITOR" \
        $LOG2CSV
fi
command -v python3 >/dev/null || { echo "python3 not found: skipped"; exit 77; }
URL='udpm://239.255.76.67:7667?ttl=0'
TMP=$(mktemp -d /tmp/rtbush_drive_test.XXXXXX)
SPID= DPID= LPID=
cleanup() {
    [ -n "$DPID" ] && kill "$DPID" 2>/dev/null || true
    [ -n "$LPID" ] && kill "$LPID" 2>/dev/null || true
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
    "$DRIVE" --lcm-url "$URL" --prefix DRV. --virtual-steer "$steer" --wall-time 2.6 \
        --controls "$HERE/../../config/controls.yaml" --screenshot "$TMP/$name.bmp" 2>"$TMP/drive_$name.stderr" &
    DPID=$!
    # meanwhile, malformed copies of a SIM_STATUS and a BUSHING_LOADS (a string length of -1,
    # which lcm 1.3.1's own decoder turns into a crash): rtbush-drive must ignore them
    (sleep 0.5 && python3 "$DIR/tests/lcm_poison.py" 239.255.76.67 7667 DRV.SIM_STATUS 17 &&
        python3 "$DIR/tests/lcm_poison.py" 239.255.76.67 7667 DRV.BUSHING_LOADS 28) \
        >"$TMP/poison_$name.log" 2>&1 &
    PPID_POISON=$!
    sleep 2.0
    "$MONITOR" --lcm-url "$URL" --prefix DRV. --once --json --timeout 3 --span 0.3 >"$TMP/$name.json"
    wait "$PPID_POISON" || { cat "$TMP/poison_$name.log"; echo "lcm_poison.py failed"; exit 1; }
    cat "$TMP/poison_$name.log"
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
python3 "$HERE/check_bmp.py" "$TMP/left.bmp" 100 --light live
echo "ok: the screenshot is not blank, shows the car and the status light lit (not grey)"

# 1b. the defaults work together: a server and rtbush-drive both without --prefix (CAR1.; the
# drive's default was "" and it showed a green light talking to nothing)
"$SERVER" --config "$DIR/config/server.yaml" \
    --scenario "$DIR/tests/data/server/flat_90.yaml" --mode realtime --rate 1000 \
    --lcm-url "$URL" --duration 3 \
    --set realtime.cpu=-1 --set realtime.fifo_priority=0 2>"$TMP/server_default.stderr" &
SPID=$!
sleep 0.3
"$DRIVE" --lcm-url "$URL" --wall-time 1.2 --screenshot "$TMP/default.bmp" \
    2>"$TMP/drive_default.stderr" || { cat "$TMP/drive_default.stderr"; exit 1; }
"$MONITOR" --lcm-url "$URL" --prefix CAR1. --send stop
wait "$SPID" || { cat "$TMP/server_default.stderr"; echo "server exit"; exit 1; }
SPID=
python3 "$HERE/check_bmp.py" "$TMP/default.bmp" 0 --light live
echo "ok: with the default prefixes rtbush-drive receives the server's state (light lit)"
if [ -n "${RB_DRIVE_KEEP_SHOT:-}" ]; then cp "$TMP/left.bmp" "$RB_DRIVE_KEEP_SHOT"; fi

# 2. right
run right 0.4
check right -1
echo "ok: a right steer turns the car right"

# 3. the keyboard
if [ -z "$LOG2CSV" ]; then echo "no rtbush-log2csv given: keyboard run skipped"; exit 0; fi
command -v lcm-logger >/dev/null || { echo "lcm-logger not found (Debian: liblcm-bin)"; exit 77; }
"$SERVER" --config "$DIR/config/server.yaml" \
    --scenario "$DIR/tests/data/server/flat_90.yaml" --mode realtime --rate 1000 \
    --lcm-url "$URL" --prefix DRV. --duration 6 \
    --set realtime.cpu=-1 --set realtime.fifo_priority=0 2>"$TMP/server_keys.stderr" &
SPID=$!
lcm-logger -q -f --lcm-url="$URL" -c 'DRV\.(DRIVER_INPUT|VEHICLE_STATE)' "$TMP/keys.lcmlog" \
    2>"$TMP/logger.stderr" &
LPID=$!
sleep 0.3
rc=0
"$DRIVE" --lcm-url "$URL" --prefix DRV. --controls "$DIR/config/controls.yaml" \
    --keys left@0.6-1.1 --wall-time 3.8 2>"$TMP/drive_keys.stderr" || rc=$?
cat "$TMP/drive_keys.stderr"
[ "$rc" -eq 0 ] || { echo "rtbush-drive --keys exit $rc"; exit 1; }
grep -q "no joystick: keyboard" "$TMP/drive_keys.stderr" || { echo "not on the keyboard"; exit 1; }
sleep 0.2
kill -INT "$LPID"; wait "$LPID" || true
LPID=
"$MONITOR" --lcm-url "$URL" --prefix DRV. --send stop
rc=0
wait "$SPID" || rc=$?
SPID=
[ "$rc" -eq 0 ] || { echo "server exit $rc"; cat "$TMP/server_keys.stderr"; exit 1; }
"$LOG2CSV" "$TMP/keys.lcmlog" "$TMP/keys" >"$TMP/l2c.out" || { cat "$TMP/l2c.out"; exit 1; }
# config/controls.yaml's keyboard: steer_rate 2 rad/s, return_time 0.25 s; held 0.5 s as
# scheduled, and as long as the drive really held it (it prints when it pushed each event: on a
# loaded machine its loop may push them late, and the angle follows the real hold)
held=$(awk '/key left down at/ {d = $(NF-1)} /key left up at/ {u = $(NF-1)} END {print u - d}' \
    "$TMP/drive_keys.stderr")
echo "left arrow held ${held} s (scheduled 0.5 s)"
python3 "$HERE/check_keys.py" "$TMP/keys/DRV.DRIVER_INPUT.csv" "$TMP/keys/DRV.VEHICLE_STATE.csv" \
    2.0 0.25 "$held" || exit 1
echo "ok: the left arrow steers left at the keyboard rate and the wheel returns to centre smoothly"
