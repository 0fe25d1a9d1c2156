#!/usr/bin/env bash
# test_logger_sigterm_netns.sh BUILD: a recording made with lcm-logger while rtbush-server is
# stopped by SIGTERM is complete up to the server's last publication, inside a private network
# namespace (tools/netns.sh; exit 77 = skipped when none can be made or lcm-logger is missing;
# LCM URLs carry ttl=0). (tests/test_logger_netns.sh records a run that ends at its duration and
# replays it; this one covers the stop by a signal.) The server runs in realtime at 1 kHz,
# driven by rtbush-csvpub, and gets SIGTERM after about 1.5 s; lcm-logger goes on 0.5 s more.
# Two loggers record; tests/reliability/lcmlog_check.py then checks that each log ends, for the
# server, with the final SIM_STATUS (STOPPED, "stopped by SIGTERM") and nothing after it, and
# that the logs hold the last 200 VEHICLE_STATE ticks up to N (as the server printed at exit);
# earlier gaps (a logger starved of CPU) are reported, not judged (lcmlog_check.py says why).
# Each logger's socket gets a 4 MB receive buffer (recv_buf_size) so that a busy machine cannot
# drop datagrams before it reads them.
set -euo pipefail
DIR=$(cd "$(dirname "$0")/../.." && pwd)
RB_DIR=$DIR
. "$DIR/tools/rb_netns_lib.sh"
rb_netns_enter "$0" "${1:-$DIR/build}"
command -v lcm-logger >/dev/null || { echo "lcm-logger not found (Debian: liblcm-bin)" >&2; exit 77; }
SERVER=$(rb_bin "$BUILD" rtbush-server) CSVPUB=$(rb_bin "$BUILD" rtbush-csvpub)
URL='udpm://239.255.76.67:7667?ttl=0'
P=LGT.
rb_scratch rtbush_logger_sigterm
lcm-logger -q -f --lcm-url="$URL&recv_buf_size=4194304" "$TMP/run1.lcmlog" 2>"$TMP/logger1.err" &
L=$!; pids+=("$L")
lcm-logger -q -f --lcm-url="$URL&recv_buf_size=4194304" "$TMP/run2.lcmlog" 2>"$TMP/logger2.err" &
L2=$!; pids+=("$L2")
sleep 0.3
"$SERVER" --config config/server.yaml --scenario tests/data/server/flat_90.yaml --variant bushing \
    --mode realtime --rate 1000 --lcm-url "$URL" --prefix "$P" --wait-start \
    --set realtime.cpu=-1 --set realtime.fifo_priority=0 2>"$TMP/server.err" &
S=$!; pids+=("$S")
"$CSVPUB" --lcm-url "$URL" --prefix "$P" --start --wait 15 --until 5 \
    config/inputs/lane_change_90.csv 2>"$TMP/csvpub.err" &
C=$!; pids+=("$C")
for _ in $(seq 300); do # until about 1.5 s of ticks (the start-up line, then 1.5 s)
    grep -q " Hz, .* substeps, mode " "$TMP/server.err" 2>/dev/null && break
    sleep 0.05
done
sleep 1.5
kill -TERM "$S"
rc=0; wait "$S" || rc=$?
kill "$C" 2>/dev/null || true
sleep 0.5
for l in "$L" "$L2"; do # datagrams the kernel dropped at each logger's sockets (/proc/net/udp)
    ino=" $(for fd in "/proc/$l/fd/"*; do readlink "$fd"; done | sed -n 's/socket:\[\(.*\)\]/\1/p' | tr '\n' ' ')"
    echo "  logger $l: $(awk -v i="$ino" 'NR > 1 && index(i, " " $10 " ") { d += $NF }
        END { print d + 0 }' /proc/net/udp) datagrams dropped by the kernel at its sockets"
done
kill -INT "$L" "$L2"; wait "$L" || true; wait "$L2" || true
[ "$rc" -eq 0 ] || fail "rtbush-server exit $rc"
line=$(grep "stopped after" "$TMP/server.err") || fail "no exit line from the server"
echo "$line"
n=$(echo "$line" | sed -n 's/.*stopped after \([0-9]*\) ticks.*/\1/p')
[ -n "$n" ] && [ "$n" -gt 500 ] || fail "the server ran only ${n:-?} ticks"
python3 "$DIR/tests/reliability/lcmlog_check.py" "$P" "$n" "$TMP/run1.lcmlog" "$TMP/run2.lcmlog" \
    || fail "the log is not complete up to the server's last publication"
echo "test_logger_sigterm_netns.sh: ok"
