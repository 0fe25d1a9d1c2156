#!/usr/bin/env bash
# demo_server.sh [BUILD]: the real-time server demo (make demo). In a private network namespace
# (tools/netns.sh; every LCM URL carries ttl=0) it starts rtbush-server at 1 kHz, bushing variant,
# on the paper's 90 km/h lane change in realtime mode (READY until START), records every channel
# with lcm-logger, plays the lane change's input CSV into it with rtbush-csvpub (which sends
# START, then the rows at real time), lets the server stop at the scenario's 3 s (SIGTERM if it
# does not), and prints the summary of the log (rtbush-logsum): timing percentiles and overruns,
# real-time factor, peak lateral acceleration, RB1 peak deformations. Writes
#   BUILD/demo_lane_change_90.lcmlog       the LCM log
#   BUILD/demo_lane_change_90_rt.csv       t, y, ay, steering, RB1 radial (for plotting)
#   BUILD/demo_server_timing.json          the server's timing report
#   BUILD/demo_lane_change_90.png          the plot (gnuplot)
# Exit 0 on success, non-zero on any failure (77: no namespace could be made).
set -euo pipefail
DIR=$(cd "$(dirname "$0")/.." && pwd)
RB_DIR=$DIR
. "$DIR/tools/rb_netns_lib.sh"
rb_netns_enter "$0" "${1:-build}"
bin() { rb_bin "$BUILD" "$1"; }
SERVER=$(bin rtbush-server) CSVPUB=$(bin rtbush-csvpub) LOGSUM=$(bin rtbush-logsum)
for t in lcm-logger gnuplot; do
    command -v $t >/dev/null || { echo "demo_server.sh: $t not found" >&2; exit 1; }
done
URL='udpm://239.255.76.67:7667?ttl=0'
PREFIX=CAR1.
SCEN=config/scenarios/lane_change_90.yaml
CSV=config/inputs/lane_change_90.csv
LOG=$BUILD/demo_lane_change_90.lcmlog
REPORT=$BUILD/demo_server_timing.json
PLOTCSV=$BUILD/demo_lane_change_90_rt.csv
PNG=$BUILD/demo_lane_change_90.png
SRVLOG=$BUILD/demo_server.stderr
rm -f "$LOG" "$PNG" "$PLOTCSV" "$REPORT"

pids=()
cleanup() {
    local p
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
}
trap cleanup EXIT

echo "== rtbush real-time server demo: $SCEN, bushing variant, 1 kHz, realtime, over $URL =="
"$CSVPUB" --check "$CSV"
lcm-logger -q -f --lcm-url="$URL" "$LOG" &
LPID=$!
pids+=("$LPID")
sleep 0.3
kill -0 "$LPID" || { echo "demo_server.sh: lcm-logger did not start" >&2; exit 1; }
"$SERVER" --config config/server.yaml --scenario "$SCEN" --variant bushing --mode realtime \
    --rate 1000 --lcm-url "$URL" --prefix "$PREFIX" --wait-start --duration 3 \
    --timing-report "$REPORT" --set realtime.cpu=-1 --set realtime.fifo_priority=0 \
    2>"$SRVLOG" &
SPID=$!
pids+=("$SPID")
# rtbush-csvpub waits for the server's READY, sends START and plays the 3 s of inputs, holds the
# last row 0.3 s (the server ends at its 3 s of simulated time) and then sends STOP, should the
# duration not have ended the run.
crc=0
"$CSVPUB" --lcm-url "$URL" --prefix "$PREFIX" --start --wait 15 --hold 0.3 --stop "$CSV" || crc=$?
# the server stops at 3 s of simulated time; SIGTERM after 5 s more
for _ in $(seq 50); do kill -0 "$SPID" 2>/dev/null || break; sleep 0.1; done
if kill -0 "$SPID" 2>/dev/null; then
    echo "demo_server.sh: the server is still running, SIGTERM" >&2
    kill -TERM "$SPID"
fi
src=0
wait "$SPID" || src=$?
sleep 0.3 # the last SIM_STATUS reaches the logger
kill -INT "$LPID" 2>/dev/null || true
wait "$LPID" || true
trap - EXIT
echo "-- server:"
sed -n '/stopped after/,$p' "$SRVLOG"
if [ "$src" -ne 0 ] || [ "$crc" -ne 0 ]; then
    echo "demo_server.sh: server exit $src, csvpub exit $crc" >&2
    cat "$SRVLOG" >&2
    exit 1
fi
echo "-- summary of $LOG ($(wc -c <"$LOG") bytes):"
"$LOGSUM" --prefix "$PREFIX" --csv "$PLOTCSV" --min-states 2500 "$LOG"

gnuplot <<GP
set terminal pngcairo size 1000,900 noenhanced font ",10"
set output "$PNG"
set datafile separator ","
set key autotitle columnhead
set multiplot layout 4,1 title "rtbush-server, 90 km/h lane change, bushing variant, 1 kHz real time"
set grid
set xlabel "t (s)"
set ylabel "y (m)"
plot "$PLOTCSV" using 1:2 with lines lw 2 title "lateral displacement"
set ylabel "a_y (m/s^2)"
plot "$PLOTCSV" using 1:3 with lines lw 2 title "lateral acceleration (chassis)"
set ylabel "angle (rad)"
plot "$PLOTCSV" using 1:4 with lines lw 2 title "steering-wheel angle (applied)"
set ylabel "radial (mm)"
plot "$PLOTCSV" using 1:(\$5*1e3) with lines lw 2 title "RB1 left radial deformation", \
     "$PLOTCSV" using 1:(\$6*1e3) with lines lw 2 title "RB1 right radial deformation"
unset multiplot
GP
[ -s "$PNG" ] || { echo "demo_server.sh: no plot written" >&2; exit 1; }
echo "plot: $PNG; log: $LOG; timing report: $REPORT"
