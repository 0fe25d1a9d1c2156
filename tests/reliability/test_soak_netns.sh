#!/usr/bin/env bash
# test_soak_netns.sh BUILD: the soak test of issue 7, inside a private network namespace
# (tools/netns.sh; exit 77 = skipped when none can be made; the LCM URL carries ttl=0).
# rtbush-server in realtime at 1 kHz (bushing variant, straight at 90 km/h) for RB_SOAK_SECONDS
# (default 60; make soak: 600) of random valid inputs and random SIM_CONTROL commands from
# rb_soak (no fault, RSS flat, the server answering every command: rb_soak.c), then STOP. From
# the server's reports at exit (--timing-report, test.accounting_report), every tick accounted
# for: ticks run + skipped + left + pending = the periods elapsed while RUNNING (on
# CLOCK_MONOTONIC), exactly; pending (releases due but not yet taken at a state change) is at
# most the catch-up backlog of a late tick, so |pending| <= 1 + catchup_max per running stretch.
set -euo pipefail
DIR=$(cd "$(dirname "$0")/../.." && pwd)
RB_DIR=$DIR
. "$DIR/tools/rb_netns_lib.sh"
rb_netns_enter "$0" "${1:-$DIR/build}"
SERVER=$(rb_bin "$BUILD" rtbush-server) SOAK=$(rb_bin "$BUILD" rb_soak)
SECONDS_SOAK=${RB_SOAK_SECONDS:-60}
URL='udpm://239.255.76.67:7667?ttl=0'
P=SOAK.
rb_scratch rtbush_soak
"$SERVER" --config config/server.yaml --scenario tests/data/server/flat_90.yaml --variant bushing \
    --mode realtime --rate 1000 --lcm-url "$URL" --prefix "$P" \
    --timing-report "$TMP/timing.json" --set test.accounting_report="$TMP/accounting.json" \
    --set realtime.cpu=-1 --set realtime.fifo_priority=0 2>"$TMP/server.err" &
S=$!; pids+=("$S")
src=0
"$SOAK" --lcm-url "$URL" --prefix "$P" --server-pid "$S" --seconds "$SECONDS_SOAK" \
    --seed "${RB_SOAK_SEED:-1}" 2>"$TMP/soak.err" || src=$?
cat "$TMP/soak.err" >&2
for _ in $(seq 50); do kill -0 "$S" 2>/dev/null || break; sleep 0.1; done
kill -0 "$S" 2>/dev/null && { echo "server still running after STOP: SIGTERM" >&2; kill -TERM "$S"; }
rc=0; wait "$S" || rc=$?
grep "stopped after" "$TMP/server.err" || true
[ "$src" -ne 2 ] || fail "rb_soak could not run"
[ "$rc" -eq 0 ] || fail "rtbush-server exit $rc (1: it entered FAULT)"
[ -s "$TMP/timing.json" ] && [ -s "$TMP/accounting.json" ] || fail "no timing or accounting report"
python3 - "$TMP/timing.json" "$TMP/accounting.json" <<'PY' || fail "ticks not accounted for"
import json, sys
t = json.load(open(sys.argv[1]))["total"]
a = json.load(open(sys.argv[2]))
catchup_max = 3  # config/server.yaml overrun.catchup_max
print("  tick accounting: %d periods elapsed while RUNNING (%.3f s in %d stretches); ticks run %d"
      " + skipped %d + left %d + pending %d = %d" % (a["elapsed_periods"], a["running_s"],
      a["segments"], a["ticks"], a["skipped"], a["left"], a["pending"], a["accounted"]))
print("  timing report: ticks %d, skipped %d, overruns %d, catch-ups %d, late publishes %d;"
      " tick p50 %.1f us, p99 %.1f us" % (t["ticks"], t["skipped"], t["overruns"], t["catchups"],
      t["late_publishes"], t["tick_ns"]["p50"] / 1e3, t["tick_ns"]["p99"] / 1e3))
bad = []
if a["ticks"] != t["ticks"] or a["skipped"] != t["skipped"]:
    bad.append("the accounting report's ticks/skipped differ from the timing report's")
if a["accounted"] != a["elapsed_periods"]:
    bad.append("%d periods elapsed, %d accounted for" % (a["elapsed_periods"], a["accounted"]))
if abs(a["pending"]) > (1 + catchup_max) * a["segments"]:
    bad.append("pending %d beyond the catch-up backlog bound" % a["pending"])
if a["left"] > 2 * a["segments"]:
    bad.append("%d releases left at %d state changes" % (a["left"], a["segments"]))
for b in bad:
    print("  FAIL: " + b)
sys.exit(1 if bad else 0)
PY
[ "$src" -eq 0 ] || fail "soak criteria (above)"
echo "test_soak_netns.sh: ok"
