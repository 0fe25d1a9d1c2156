#!/usr/bin/env bash
# test_flood_netns.sh BUILD: the flood test of issue 7, inside a private network namespace
# (tools/netns.sh; exit 77 = skipped when none can be made; the LCM URL carries ttl=0).
# rtbush-server in realtime at 1 kHz (bushing variant, straight at 90 km/h), 250-tick TIMING
# windows published at 4 Hz so that each TIMING carries a fresh window; rb_flood drives it
# through quiet (DRIVER_INPUT at the normal 500 Hz), x10 and x100 (5 and 50 kHz) phases, twice,
# plus garbage datagrams on all six channels, quiet phases in between, and judges each flood
# phase against the quiet phases around it: compute p50 / p99 (p99 with SCHED_FIFO only) and the
# loop thread's CPU per tick within 20 % (x100 without real-time priority: 50 %, below) where the machine's quiet-to-quiet
# spread can resolve it (else within 2 x only),
# VmRSS flat, the rejected counters against the garbage sent, no fault (rb_flood.c says why each
# bound holds). Exit 77 when the machine could not send any flood phase at 75 % of its rate.
# RB_FLOOD_PHASES overrides the phases (name:seconds,...).
set -euo pipefail
DIR=$(cd "$(dirname "$0")/../.." && pwd)
RB_DIR=$DIR
. "$DIR/tools/rb_netns_lib.sh"
rb_netns_enter "$0" "${1:-$DIR/build}"
SERVER=$(rb_bin "$BUILD" rtbush-server) FLOOD=$(rb_bin "$BUILD" rb_flood)
URL='udpm://239.255.76.67:7667?ttl=0'
P=FLOOD.
rb_scratch rtbush_flood
# The tick thread runs as the server is meant to run, SCHED_FIFO (priority RB_FLOOD_FIFO, default
# 80) on CPU 1, its receive thread SCHED_FIFO 70 on both CPUs (realtime.receive_priority), when
# the machine permits it (root, or an rtprio limit; netns.sh then uses unshare --net); x10 and
# x100 are then judged at 1.2 (the issue's 20 %), the p99 too where a core is to spare. Without
# (RB_FLOOD_FIFO=0, or not permitted) the flood's own threads compete with the tick for the two
# cores: p50 and the loop's CPU are judged, x100 at 1.5 (RB_FLOOD_X100).
# Measured 2026-12-13 with SCHED_FIFO, after the receive thread got its own socket (rx.c), 6 runs:
# where the quiet-to-quiet spread resolved 20 %, x10 and x100 compute p50 0.99-1.02, loop CPU
# 0.89-1.05, p99 1.03-1.12 of the quiet phases (0.74-1.39 where spreads of 1.24-1.82 did not); the rejected counters exact, 0 kernel drops, the
# receive thread ~2.6 us of CPU per datagram at x100. Before it, LCM's read thread
# inherited the tick's FIFO priority and CPU, read ahead of the receiver and dropped ~1100 of
# 16,000 inputs in its queue, counted nowhere. Without priority, x100 p50 1.29 in a run with a
# compiler on the other core (1.01-1.03 calm).
fifo=0 cpu=-1 prio=0 rxprio=0 pin= x100=${RB_FLOOD_X100:-1.5}
if [ "${RB_FLOOD_FIFO:-80}" -gt 0 ] && [ "$(nproc)" -ge 2 ] &&
    chrt -f "${RB_FLOOD_FIFO:-80}" true 2>/dev/null; then
    fifo=1 cpu=${RB_FLOOD_CPU:-1} prio=${RB_FLOOD_FIFO:-80} x100=${RB_FLOOD_X100:-1.2}
    rxprio=$((prio > 10 ? prio - 10 : prio - 1))
    # the flood stands for traffic from the network: it must not run on the tick's own CPU
    # (there its socket buffers are freed in the tick's softirq time and it takes the tick's
    # caches while the tick sleeps: +5 to +15 % tick CPU at x100, perf), so it runs on the
    # others, like the server's receive thread
    pin="taskset -c $(seq -s, 0 $(($(nproc) - 1)) | tr , '\n' | grep -vx "$cpu" | paste -sd,)"
fi
echo "test_flood_netns.sh: tick thread $([ $fifo = 1 ] && echo "SCHED_FIFO $prio on CPU $cpu" ||
    echo "SCHED_OTHER (no real-time priority here)")"
"$SERVER" --config config/server.yaml --scenario tests/data/server/flat_90.yaml --variant bushing \
    --mode realtime --rate 1000 --lcm-url "$URL" --prefix "$P" \
    --timing-report "$TMP/timing.json" --set timing.window_ticks=250 --set publish.TIMING=4 \
    --set realtime.cpu=$cpu --set realtime.fifo_priority=$prio \
    --set realtime.receive_priority=$rxprio 2>"$TMP/server.err" &
S=$!; pids+=("$S")
frc=0
$pin "$FLOOD" --lcm-url "$URL" --prefix "$P" --server-pid "$S" --json "$TMP/flood.json" \
    --server-fifo "$fifo" --max-ratio-x100 "$x100" \
    --timing-advisory "${RB_FLOOD_TIMING_ADVISORY:-0}" \
    ${RB_FLOOD_PHASES:+--phases "$RB_FLOOD_PHASES"} \
    ${RB_FLOOD_RSS_KB:+--max-rss-growth-kb "$RB_FLOOD_RSS_KB"} 2>"$TMP/flood.err" || frc=$?
cat "$TMP/flood.err" >&2
kill -TERM "$S" 2>/dev/null || true
rc=0; wait "$S" || rc=$?
grep "stopped after" "$TMP/server.err" || true
[ "$frc" -ne 2 ] || fail "rb_flood could not run"
if [ "$frc" -eq 3 ]; then
    echo "test_flood_netns.sh: skipped: the machine could not send the flood at its rate" >&2
    exit 77
fi
[ "$rc" -eq 0 ] || fail "rtbush-server exit $rc"
[ "$frc" -eq 0 ] || fail "flood criteria (above)"
echo "test_flood_netns.sh: ok"
