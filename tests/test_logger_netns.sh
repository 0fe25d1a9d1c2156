#!/usr/bin/env bash
# test_logger_netns.sh BUILD: lcm-logger records a server run and lcm-logplayer replays its
# recorded inputs into a second server, inside a private network namespace (tools/netns.sh;
# exit 77 = skipped when none can be made; every LCM URL carries ttl=0).
#   1. rtbush-server, realtime at 1 kHz, bushing variant, 90 km/h lane change, prefix LG., on
#      port 7667, driven for 1 s by rtbush-csvpub (the first second of the lane change's CSV),
#      every channel recorded by lcm-logger into run1.lcmlog.
#   2. A second rtbush-server in lockstep (one tick per input) on port 7668, fed by lcm-logplayer
#      with only LG.DRIVER_INPUT of run1.lcmlog (--regexp), recorded into run2.lcmlog; its
#      steering rate limit is off (one 1 ms tick per 10 ms row would rate-limit every step).
#   3. rtbush-logsum --check-inputs: every logged input was applied by the second server (a
#      VEHICLE_STATE with its seq as input_seq and its steering-wheel angle) and no other.
set -euo pipefail
DIR=$(cd "$(dirname "$0")/.." && pwd)
RB_DIR=$DIR
. "$DIR/tools/rb_netns_lib.sh"
rb_netns_enter "$0" "${1:-$DIR/build}"
bin() { rb_bin "$BUILD" "$1"; }
SERVER=$(bin rtbush-server) CSVPUB=$(bin rtbush-csvpub) LOGSUM=$(bin rtbush-logsum)
for t in lcm-logger lcm-logplayer; do
    command -v $t >/dev/null || { echo "test_logger_netns.sh: $t not found (Debian: liblcm-bin)" >&2; exit 77; }
done
URL1='udpm://239.255.76.67:7667?ttl=0'
URL2='udpm://239.255.76.67:7668?ttl=0'
P=LG.
SCEN=config/scenarios/lane_change_90.yaml
rb_scratch rtbush_logger_test
server_up() { # wait for the server's start-up line (printed once it is open)
    local i
    for i in $(seq 200); do
        grep -q " Hz, .* substeps, mode " "$1" 2>/dev/null && return 0
        kill -0 "$2" 2>/dev/null || return 1
        sleep 0.05
    done
    return 1
}
COMMON=(--config config/server.yaml --scenario "$SCEN" --variant bushing --rate 1000
        --prefix "$P" --set realtime.cpu=-1 --set realtime.fifo_priority=0 --no-rt)

echo "-- 1. record a 1 s realtime run"
lcm-logger -q -f --lcm-url="$URL1" "$TMP/run1.lcmlog" 2>"$TMP/logger1.err" &
L1=$!; pids+=("$L1")
sleep 0.3
"$SERVER" "${COMMON[@]}" --mode realtime --lcm-url "$URL1" --wait-start --duration 1 \
    2>"$TMP/server1.err" &
S1=$!; pids+=("$S1")
"$CSVPUB" --lcm-url "$URL1" --prefix "$P" --start --wait 15 --until 1.0 --hold 0.2 --stop \
    config/inputs/lane_change_90.csv 2>"$TMP/csvpub.err" || fail "rtbush-csvpub failed"
rc=0; wait "$S1" || rc=$?
[ "$rc" -eq 0 ] || fail "server 1 exit $rc"
sleep 0.3
kill -INT "$L1"; wait "$L1" || true
# complete: a VEHICLE_STATE for every tick the server simulated (it publishes each one at 1 kHz).
# The STOP comes on the wall clock (csvpub --until 1.0 --hold 0.2), so on a loaded machine the
# server may have simulated less than its 1 s by then (0.756 s at a real-time factor of 0.64):
# the count is judged against the log's own simulated time, not against a fixed 900.
"$LOGSUM" --prefix "$P" --min-states 300 --json "$TMP/run1.json" "$TMP/run1.lcmlog" ||
    fail "run 1 log incomplete"
python3 - "$TMP/run1.json" <<'PY' || fail "run 1 log incomplete"
import json, sys
d = json.load(open(sys.argv[1]))
n, sim = d["counts"]["vehicle_state"], d["simulated_s"]
print("run 1: %d VEHICLE_STATE over %.3f s simulated (real-time factor %.3f)"
      % (n, sim, d["real_time_factor"]))
assert sim >= 0.3, "the server simulated only %.3f s" % sim
assert n >= round(sim * 1000) + 1 - 2, "%d VEHICLE_STATE for %.3f s at 1 kHz" % (n, sim)
PY

echo "-- 2. replay only ${P}DRIVER_INPUT into a lockstep server"
lcm-logger -q -f --lcm-url="$URL2" "$TMP/run2.lcmlog" 2>"$TMP/logger2.err" &
L2=$!; pids+=("$L2")
# one 1 ms tick per 10 ms input row: without a steering rate limit each tick reaches the input's
# angle, so VEHICLE_STATE.steering_wheel_angle must equal the logged one
"$SERVER" "${COMMON[@]}" --mode lockstep --lcm-url "$URL2" \
    --set input.steer_rate_limit_rad_s=0 2>"$TMP/server2.err" &
S2=$!; pids+=("$S2")
server_up "$TMP/server2.err" "$S2" || fail "server 2 did not start"
sleep 0.2
lcm-logplayer --regexp="^LG\\.DRIVER_INPUT\$" --lcm-url="$URL2" "$TMP/run1.lcmlog" \
    >"$TMP/player.err" 2>&1 || fail "lcm-logplayer failed"
sleep 0.3
kill -TERM "$S2"
rc=0; wait "$S2" || rc=$?
[ "$rc" -eq 0 ] || fail "server 2 exit $rc"
sleep 0.2
kill -INT "$L2"; wait "$L2" || true
grep "stopped after" "$TMP/server2.err" || true

echo "-- 3. the second server applied the recorded inputs"
"$LOGSUM" --check-inputs --prefix "$P" "$TMP/run1.lcmlog" "$TMP/run2.lcmlog" \
    || fail "replayed inputs were not applied as recorded"
echo "test_logger_netns.sh: ok"
