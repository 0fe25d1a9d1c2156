#!/usr/bin/env bash
# test_valgrind_server.sh BUILD: valgrind memcheck of a short rtbush-server session, inside a
# private network namespace (tools/netns.sh; exit 77 = skipped when none can be made, or when
# valgrind is missing; the LCM URL carries ttl=0). The server (asfast, bushing variant, 1.5 s
# of simulated time after the last START) is opened, started, paused, resumed, reset and
# started again with rtbush-monitor --send, while rb_flood sends DRIVER_INPUT at 10 times the
# normal rate plus garbage on every channel (every failed-decode path of the handlers), and it
# stops at its duration. Memcheck must report zero errors and zero definite or indirect leaks
# (--errors-for-leak-kinds=definite,indirect with --error-exitcode); "possibly lost" and
# "still reachable" blocks (LCM's and GLib's static allocations) are not errors.
# tests/reliability/valgrind.supp holds the suppressions, each with why.
set -euo pipefail
DIR=$(cd "$(dirname "$0")/../.." && pwd)
command -v valgrind >/dev/null || { echo "test_valgrind_server.sh: valgrind not found (tools/deps.sh)" >&2; exit 77; }
RB_DIR=$DIR
. "$DIR/tools/rb_netns_lib.sh"
rb_netns_enter "$0" "${1:-$DIR/build}"
SERVER=$(rb_bin "$BUILD" rtbush-server) FLOOD=$(rb_bin "$BUILD" rb_flood)
MONITOR=$(rb_bin "$BUILD/clients/monitor" rtbush-monitor)
URL='udpm://239.255.76.67:7667?ttl=0'
P=VG.
rb_scratch rtbush_valgrind
send() { "$MONITOR" --lcm-url "$URL" --prefix "$P" --send "$1" >/dev/null || fail "could not send $1"; }
valgrind --tool=memcheck --error-exitcode=99 --leak-check=full \
    --show-leak-kinds=definite,indirect --errors-for-leak-kinds=definite,indirect \
    --suppressions="$DIR/tests/reliability/valgrind.supp" --log-file="$TMP/valgrind.log" \
    "$SERVER" --config config/server.yaml --scenario tests/data/server/flat_90.yaml \
    --variant bushing --mode asfast --lcm-url "$URL" --prefix "$P" --duration 1.5 --wait-start \
    --no-rt 2>"$TMP/server.err" &
S=$!; pids+=("$S")
for _ in $(seq 600); do # settling under valgrind takes a while
    grep -q " Hz, .* substeps, mode " "$TMP/server.err" 2>/dev/null && break
    kill -0 "$S" 2>/dev/null || break
    sleep 0.1
done
grep -q " Hz, .* substeps, mode " "$TMP/server.err" || fail "the server under valgrind did not start"
"$FLOOD" --lcm-url "$URL" --prefix "$P" --server-pid "$S" --phases x1:4 --no-judge 1 \
    2>"$TMP/flood.err" &
F=$!; pids+=("$F")
sleep 0.3
send start; sleep 0.4
send pause; sleep 0.3
send resume; sleep 0.4
send reset; sleep 0.3
send start
rc=0
for _ in $(seq 1200); do kill -0 "$S" 2>/dev/null || break; sleep 0.1; done
kill -0 "$S" 2>/dev/null && { echo "server still running after 120 s: SIGTERM" >&2; kill -TERM "$S"; }
wait "$S" || rc=$?
wait "$F" || true
grep "stopped after" "$TMP/server.err" || true
cp "$TMP/valgrind.log" /tmp/h2_valgrind_last.log 2>/dev/null || true
grep -E "ERROR SUMMARY|definitely lost|indirectly lost|possibly lost|still reachable" \
    "$TMP/valgrind.log" || true
[ "$rc" -ne 99 ] || { cat "$TMP/valgrind.log" >&2; fail "memcheck found errors or leaks"; }
[ "$rc" -eq 0 ] || fail "rtbush-server exit $rc"
grep -q "ERROR SUMMARY: 0 errors" "$TMP/valgrind.log" || fail "no clean ERROR SUMMARY"
echo "test_valgrind_server.sh: ok"
