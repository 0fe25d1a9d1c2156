#!/usr/bin/env bash
# test_flood_netns.sh BUILD: the flood test of issue 7, inside a private network namespace
# (tools/netns.sh; exit 77 = skipped when none can be made; the LCM URL carries ttl=0).
# rtbush-server in realtime at 1 kHz (bushing variant, straight at 90 km/h), 250-tick TIMING
# windows published at 4 Hz so that each TIMING carries a fresh window; rb_flood drives it
# through quiet (DRIVER_INPUT at the normal 500 Hz), x10 and x100 (5 and 50 kHz) phases, twice,
# plus garbage datagrams on all six channels, quiet phases in between, and judges each flood
# phase against the quiet phases around it: compute p50 / p99 (p99 with SCHED_FIFO only) and the
# loop thread's CPU per tick within 20 % (x100: 50 %, below) where the machine's quiet-to-quiet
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
# The tick thread runs without real-time priority by default: the flood's own threads then
# compete with the tick for the 2 cores, and rb_flood judges p50 and the loop's CPU per tick, not
# the p99 (it says why). RB_FLOOD_FIFO=80 (as root: netns.sh then uses unshare --net) gives it
# SCHED_FIFO 80 on CPU 1 and judges the p99 too; not the default, because there the rejected
# counters come out short by more than the kernel's drops (2026-12-13: ~1100 of 16,000 with 745
# kernel drops, in 3 runs of 5): DRIVER_INPUT lost inside LCM 1.3.1 (its subscription queue,
# capacity 1024, drops silently when the receiver thread is descheduled; with no limit the
# server's memory grows instead), which no counter sees. Measured 2026-12-13 after SIM_STATUS
# stopped answering each rejection (one status a tick at 100x before): SCHED_FIFO, x10 and x100
# compute p50 0.97-1.02, loop CPU 0.89-0.97, p99 0.98-1.09 (1.30-1.35 in a CI run that left no
# core to spare, not judged there) of the quiet phases; SCHED_OTHER,
# x100 p50 and loop CPU 1.01-1.03 on a calm machine (1.08-1.37 before), 1.21-1.22 in a run with
# 38,000 kernel drops, so x100 stays judged at 1.5 here (x10 at 1.2).
fifo=0 cpu=-1 prio=0
if [ "${RB_FLOOD_FIFO:-0}" -gt 0 ] && [ "$(nproc)" -ge 2 ] &&
    chrt -f "$RB_FLOOD_FIFO" true 2>/dev/null; then
    fifo=1 cpu=${RB_FLOOD_CPU:-1} prio=$RB_FLOOD_FIFO
fi
echo "test_flood_netns.sh: tick thread $([ $fifo = 1 ] && echo "SCHED_FIFO $prio on CPU $cpu" ||
    echo "SCHED_OTHER (no real-time priority here)")"
"$SERVER" --config config/server.yaml --scenario tests/data/server/flat_90.yaml --variant bushing \
    --mode realtime --rate 1000 --lcm-url "$URL" --prefix "$P" \
    --timing-report "$TMP/timing.json" --set timing.window_ticks=250 --set publish.TIMING=4 \
    --set realtime.cpu=$cpu --set realtime.fifo_priority=$prio 2>"$TMP/server.err" &
S=$!; pids+=("$S")
frc=0
"$FLOOD" --lcm-url "$URL" --prefix "$P" --server-pid "$S" --json "$TMP/flood.json" \
    --server-fifo "$fifo" --max-ratio-x100 "${RB_FLOOD_X100:-1.5}" \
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
