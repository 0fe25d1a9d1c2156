#!/usr/bin/env bash
# test_faults_netns.sh BUILD: the fault-injection cases of issue 7, inside a private network
# namespace (tools/netns.sh; exit 77 = skipped when none can be made; LCM URLs carry ttl=0).
# One rtbush-server per case (realtime, 1 kHz, bushing variant, straight at 90 km/h), driven and
# checked by rb_faults (rb_faults.c says what each case must report):
#   nonfinite  test.inject_nonfinite=1500: FAULT naming the non-finite state, recovered by
#              `rtbush-monitor --send reset` and a START; the server exits 1 (it faulted);
#   stall      the input source stops: watchdog, degraded, braking; inputs return: ok;
#   sigstop    SIGSTOP 0.5 s then SIGCONT, with the default policy (catchup) and with skip
#              (TIMING at every tick, so that the skip of the stop stands apart).
# The cases run one after the other, each on its own port, so they never see each other.
set -euo pipefail
DIR=$(cd "$(dirname "$0")/../.." && pwd)
RB_DIR=$DIR
. "$DIR/tools/rb_netns_lib.sh"
rb_netns_enter "$0" "${1:-$DIR/build}"
SERVER=$(rb_bin "$BUILD" rtbush-server) FAULTS=$(rb_bin "$BUILD" rb_faults)
MONITOR=$(rb_bin "$BUILD/clients/monitor" rtbush-monitor)
rb_scratch rtbush_faults
port=7680
run_case() { # NAME EXPECTED_EXIT [SERVER OPTIONS...] -- [RB_FAULTS OPTIONS...]
    local name=$1 want=$2
    shift 2
    local sopts=() fopts=()
    while [ $# -gt 0 ] && [ "$1" != -- ]; do sopts+=("$1"); shift; done
    [ $# -gt 0 ] && shift
    fopts=("$@")
    port=$((port + 1))
    local url="udpm://239.255.76.67:$port?ttl=0" p="FAULT$port."
    echo "-- $name"
    "$SERVER" --config config/server.yaml --scenario tests/data/server/flat_90.yaml \
        --variant bushing --mode realtime --rate 1000 --lcm-url "$url" --prefix "$p" \
        --set realtime.cpu=-1 --set realtime.fifo_priority=0 "${sopts[@]}" \
        2>"$TMP/server_$name.err" &
    local s=$!
    pids+=("$s")
    local frc=0
    "$FAULTS" --lcm-url "$url" --prefix "$p" --server-pid "$s" "${fopts[@]}" || frc=$?
    for _ in $(seq 50); do kill -0 "$s" 2>/dev/null || break; sleep 0.1; done
    kill -0 "$s" 2>/dev/null && { echo "server still running after STOP: SIGTERM" >&2; kill -TERM "$s"; }
    local rc=0
    wait "$s" || rc=$?
    grep "stopped after" "$TMP/server_$name.err" || true
    [ "$frc" -eq 0 ] || fail "case $name: rb_faults exit $frc"
    [ "$rc" -eq "$want" ] || fail "case $name: rtbush-server exit $rc, expected $want"
}
run_case nonfinite 1 --set test.inject_nonfinite=1500 -- --case nonfinite --inject-tick 1500 \
    --reset-cmd "$MONITOR --lcm-url udpm://239.255.76.67:7681?ttl=0 --prefix FAULT7681. --send reset"
run_case stall 0 -- --case stall
run_case sigstop_catchup 0 --set publish.TIMING=1000 -- --case sigstop --policy catchup
run_case sigstop_skip 0 --set publish.TIMING=1000 --set overrun.policies=skip -- \
    --case sigstop --policy skip
echo "test_faults_netns.sh: ok"
