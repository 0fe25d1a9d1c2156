#!/usr/bin/env bash
# test_server_rt10.sh BUILD: a 10 s real-time run at 1 kHz inside a private network namespace
# (tools/netns.sh; exit 77 = skipped when none can be made; the LCM URL carries ttl=0):
# rtbush-server (bushing variant, straight at 90 km/h, tests/data/server/flat_90.yaml) driven by
# rtbush-csvpub with a gentle 10.5 s steering weave at 100 Hz, every channel recorded by
# lcm-logger. Prints the tick percentiles of the server's --timing-report JSON. Fails only on a
# fault (SIM_STATUS FAULT, TIMING HEALTH_FAULT, a non-zero exit) or missing messages (fewer than
# 9000 VEHICLE_STATE, 90 TIMING, no timing report): timing figures are reported, never judged, as
# this machine is shared and noisy.
set -euo pipefail
DIR=$(cd "$(dirname "$0")/.." && pwd)
RB_DIR=$DIR
. "$DIR/tools/rb_netns_lib.sh"
rb_netns_enter "$0" "${1:-$DIR/build}"
bin() { rb_bin "$BUILD" "$1"; }
SERVER=$(bin rtbush-server) CSVPUB=$(bin rtbush-csvpub) LOGSUM=$(bin rtbush-logsum)
command -v lcm-logger >/dev/null || { echo "test_server_rt10.sh: lcm-logger not found (Debian: liblcm-bin)" >&2; exit 77; }
URL='udpm://239.255.76.67:7667?ttl=0'
P=RT10.
rb_scratch rtbush_rt10
awk 'BEGIN { print "time,steering_wheel_angle,throttle,brake";
             for (i = 0; i <= 1050; i++) { t = i / 100;
                 printf "%.2f,%.6f,0.05,0\n", t, 0.05 * sin(2 * 3.14159265358979 * 0.5 * t) } }' \
    >"$TMP/weave.csv"

lcm-logger -q -f --lcm-url="$URL" "$TMP/run.lcmlog" 2>"$TMP/logger.err" &
L=$!; pids+=("$L")
sleep 0.3
"$SERVER" --config config/server.yaml --scenario tests/data/server/flat_90.yaml --variant bushing \
    --mode realtime --rate 1000 --lcm-url "$URL" --prefix "$P" --wait-start --duration 10 \
    --timing-report "$TMP/timing.json" --set realtime.cpu=-1 --set realtime.fifo_priority=0 \
    2>"$TMP/server.err" &
S=$!; pids+=("$S")
crc=0
"$CSVPUB" --lcm-url "$URL" --prefix "$P" --start --wait 15 --hold 0.2 --stop "$TMP/weave.csv" \
    2>"$TMP/csvpub.err" || crc=$?
for _ in $(seq 50); do kill -0 "$S" 2>/dev/null || break; sleep 0.1; done
kill -0 "$S" 2>/dev/null && { echo "server still running: SIGTERM" >&2; kill -TERM "$S"; }
rc=0; wait "$S" || rc=$?
sleep 0.3
kill -INT "$L"; wait "$L" || true
[ "$crc" -eq 0 ] || fail "rtbush-csvpub exit $crc"
[ "$rc" -eq 0 ] || fail "rtbush-server exit $rc"
grep "stopped after" "$TMP/server.err" || true
[ -s "$TMP/timing.json" ] || fail "no timing report"

echo "-- tick percentiles (server --timing-report, since start; us)"
if command -v python3 >/dev/null; then
    python3 - "$TMP/timing.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
t = r["total"]
print("  ticks %d, overruns %d, skipped %d, late publishes %d, catch-ups %d, real-time factor %.4f"
      % (t["ticks"], t["overruns"], t["skipped"], t["late_publishes"], t["catchups"],
         t["real_time_factor"]))
for k in sorted(x for x in t if x.endswith("_ns")):
    q = t[k]
    print("  %-10s n %6d  p50 %8.1f  p99 %8.1f  p99.9 %8.1f  max %8.1f" % (k[:-3], q["n"],
          q["p50"] / 1e3, q["p99"] / 1e3, q["p999"] / 1e3, q["max"] / 1e3))
PY
else
    cat "$TMP/timing.json"
fi
echo "-- log"
"$LOGSUM" --prefix "$P" --min-states 9000 "$TMP/run.lcmlog" >"$TMP/sum.txt" \
    || { cat "$TMP/sum.txt"; fail "fault or missing messages in the log"; }
cat "$TMP/sum.txt"
nt=$(sed -n 's/.* \([0-9]*\) TIMING,.*/\1/p' "$TMP/sum.txt")
[ "${nt:-0}" -ge 90 ] || fail "only ${nt:-0} TIMING messages (at least 90 expected)"
echo "test_server_rt10.sh: ok"
