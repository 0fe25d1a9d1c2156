#!/usr/bin/env bash
# test_control_netns.sh BUILD: issue 14's server-side findings over udpm (ttl=0) inside a private
# network namespace (tools/netns.sh; exit 77 = skipped when none can be made). Run from the
# source top. rtbush-server in realtime at 1 kHz (SCHED_FIFO on CPU 1 when permitted), its
# SET_SCENARIO folder a scratch one (control.scenario_dirs), lcm-logger recording the bus:
#   1. SET_SCENARIO of a scenario whose inputs are a FIFO nobody writes, of one whose 40 MB input
#      CSV loads for a second on the worker and fails on its last line, of one over
#      control.max_csv_bytes, of one whose inputs are a 0600 secret, of /etc/shadow and of the
#      secret itself: VEHICLE_STATE keeps arriving at the tick rate meanwhile (at least 90 % of
#      the ticks, no gap over 50 ms, 200 ms under the sanitizers; before the fix the FIFO froze the loop for good and the CSV
#      for seconds) and each error arrives on SIM_STATUS; then no 8-character piece of the
#      secret is anywhere in the recorded log.
#   2. The unsigned SIM_CONTROL sequence per sender (control_netns_client seq).
#   3. A forged-control flood (60 000 SIM_CONTROL envelopes a second under a key the server does
#      not have) on a keyed server: the median window compute p99 of the flood within 20 % of the
#      quiet phases' (with SCHED_FIFO; without it, within 2 x: the flood's own threads then
#      share the tick's two cores), the server RUNNING throughout. RB_CONTROL_FLOOD_RATE,
#      RB_CONTROL_FLOOD_S override rate and length.
set -euo pipefail
DIR=$(cd "$(dirname "$0")/.." && pwd)
RB_DIR=$DIR
. "$DIR/tools/rb_netns_lib.sh"
rb_netns_enter "$0" "${1:?usage: test_control_netns.sh BUILD}"
SERVER=$(rb_bin "$BUILD" rtbush-server) CLIENT=$(rb_bin "$BUILD" control_netns_client)
KEYGEN=$(rb_bin "$BUILD" rtbush-keygen)
command -v lcm-logger >/dev/null || { echo "lcm-logger not found (Debian: liblcm-bin)" >&2; exit 77; }
URL='udpm://239.255.76.67:7667?ttl=0'
P=CTL.
rb_scratch rtbush_control_netns
SECRET=8f14e45fceea167a5a36dedd4bea2543c9f0e2b1d7a0c3e5f6a7b8c9d0e1f2a3

rt=(--no-rt --set realtime.cpu=-1 --set realtime.fifo_priority=0)
fifo=0
if [ "$(nproc)" -ge 2 ] && chrt -f 80 true 2>/dev/null; then
    rt=(--set realtime.cpu=1 --set realtime.fifo_priority=80 --set realtime.receive_priority=70)
    fifo=1
fi
echo "test_control_netns.sh: tick thread $([ $fifo = 1 ] && echo "SCHED_FIFO 80 on CPU 1" ||
    echo "SCHED_OTHER (no real-time priority here)")"

mkdir -p "$TMP/scen"
VEH=$DIR/config/vehicles/paper_car.yaml ROAD=$DIR/config/roads/flat.yaml
scen() { # NAME INPUTS
    printf 'scenario:\n  name: t\n  vehicle: %s\n  road: %s\n  inputs: %s\n  speed_kmh: 90\n  duration: 100\n  settle: 0.3\n' \
        "$VEH" "$ROAD" "$2" >"$TMP/scen/$1"
}
mkfifo "$TMP/inputs.fifo"
scen fifo.yaml "$TMP/inputs.fifo"
python3 - "$TMP/big.csv" <<'EOF'
import sys
with open(sys.argv[1], "w") as f:
    f.write("time,steering_wheel_angle,throttle,brake\n")
    for b in range(20):  # 2 million rows, 40 MB, time increasing
        f.write("".join("%d.%04d,0.0,0.1,0.0\n" % (b * 10 + k // 10000, k % 10000)
                        for k in range(100000)))
    f.write("oops,not,a,row\n")
EOF
scen big.yaml "$TMP/big.csv"
scen over.yaml "$TMP/big.csv"
printf '%s\n' "$SECRET" >"$TMP/secret.key"; chmod 600 "$TMP/secret.key"
scen secret.yaml "$TMP/secret.key"

echo "-- 1. SET_SCENARIO never stops the loop, and quotes no file"
lcm-logger -q -f --lcm-url="$URL" "$TMP/bus.lcmlog" 2>"$TMP/logger.err" &
L=$!; pids+=("$L")
common=(--config config/server.yaml --scenario tests/data/server/flat_90.yaml --variant bushing
        --mode realtime --rate 1000 --lcm-url "$URL" --prefix "$P" "${rt[@]}"
        --set "control.scenario_dirs=$TMP/scen" --set control.absolute_paths=true)
# the 2-million-row CSV takes a few seconds to read under the sanitizers: the worker's limit (10 s
# by default) raised to 18 s, under the client's 20 s wait, so that this case tests the error's
# position and the stream, not the machine's load (test_server.c tests the timeout itself)
"$SERVER" "${common[@]}" --set control.max_csv_bytes=100000000 \
    --set control.prepare_timeout_s=18 2>"$TMP/server.err" &
S=$!; pids+=("$S")
for i in $(seq 200); do
    grep -q " Hz, .* substeps" "$TMP/server.err" 2>/dev/null && break
    kill -0 "$S" 2>/dev/null || fail "server exited"
    sleep 0.05
done
# The gap is the client's: LCM's arrival times in this process, which shares the machine's two
# cores with another ctest job. Under the sanitizers (a server linked with libasan) that job runs
# ~3 times slower and the client was seen descheduled for 83 ms while the server missed no tick
# (gap_ticks 1, 97 % of the ticks in the window): there the bound is 200 ms, still far below the
# freezes this checks for (2.9 s for a 10-million-row CSV, for ever for a FIFO). The share of the
# window's ticks that arrive is 90 % at least, and under the sanitizers 50 %: there the bushing
# car's tick (mrkc2 since issue 18, more and smaller calls than rkc2) ran slower than real time
# beside another ctest job, 783 of 924 ticks (85 %) with no tick missed (gap_ticks 1); a freeze
# leaves almost none.
GAP_MS=50
RATIO=0.9
if ldd "$SERVER" 2>/dev/null | grep -q libasan; then GAP_MS=200 RATIO=0.5; fi
check() { # PATH WANT: the error WANT arrives, the stream goes on meanwhile
    local out
    out=$("$CLIENT" scenario "$URL" "$P" "$1" 1000 20) || { echo "$out"; fail "set_scenario $1: no end"; }
    echo "  $(basename "$1"): $out"
    grep -q -- "$2" <<<"$out" || fail "set_scenario $1: not \"$2\""
    python3 - "$out" "$GAP_MS" "$RATIO" <<'EOF' || fail "set_scenario $1: the stream stalled"
import sys
w = sys.argv[1].split()
states, expected, gap_ms = int(w[1]), float(w[3]), float(w[5])
# RATIO of the ticks, no gap over GAP_MS (the freeze was 2.9 s for a 10-million-row CSV, and for
# ever for a FIFO); the wait is short for the refusals: judge the ratio only over 100 ticks
ok = gap_ms <= float(sys.argv[2]) and (expected < 100 or states >= float(sys.argv[3]) * expected)
print("    %d of %.0f ticks, largest gap %.1f ms: %s" % (states, expected, gap_ms,
      "ok" if ok else "FAIL"))
sys.exit(0 if ok else 1)
EOF
}
check "$TMP/scen/fifo.yaml" "not a regular file"
check "$TMP/scen/big.yaml" "big.csv:2000002:[0-9]* (the cause is in the server.s log)"
check "$TMP/scen/secret.yaml" "secret.key:1:1 (the cause is in the server's log)"
check /etc/shadow "absolute paths are refused\|outside the scenario folders"
check "$TMP/secret.key" "outside the scenario folders"
check "$TMP/scen/../secret.key" "outside the scenario folders"
kill -TERM "$S"; wait "$S" || fail "server exit $?"
pids=("$L")
# the same limits at their defaults: the 40 MB CSV is over control.max_csv_bytes (16 MiB)
"$SERVER" "${common[@]}" 2>"$TMP/server2.err" &
S=$!; pids+=("$S")
sleep 1.5
check "$TMP/scen/over.yaml" "above control.max_csv_bytes"
kill -TERM "$S"; wait "$S" || fail "server exit $?"
sleep 0.3
kill -INT "$L"; wait "$L" || true
grep -q "unknown column '$SECRET'" "$TMP/server.err" ||
    fail "the server's own log lacks the loader's full message"
python3 - "$TMP/bus.lcmlog" "$SECRET" <<'EOF' || fail "the secret is on the bus"
import sys
data, secret = open(sys.argv[1], "rb").read(), sys.argv[2].encode()
hits = [secret[k:k + 8] for k in range(len(secret) - 7) if secret[k:k + 8] in data]
print("  %d bytes of bus log, %d of the secret's 57 8-character pieces found in it" % (len(data),
      len(hits)))
sys.exit(1 if hits or len(data) < 100000 else 0)
EOF

echo "-- 2. the unsigned SIM_CONTROL sequence, per sender"
"$SERVER" --config config/server.yaml --scenario tests/data/server/flat_90.yaml --mode realtime \
    --rate 1000 --lcm-url "$URL" --prefix "$P" "${rt[@]}" 2>"$TMP/server3.err" &
S=$!; pids=("$S")
sleep 1.5
"$CLIENT" seq "$URL" "$P" || fail "sequence rule"
kill -TERM "$S"; wait "$S" || fail "server exit $?"

echo "-- 3. a forged-control flood does not move the tick"
"$KEYGEN" "$TMP/k.key" 2>/dev/null && "$KEYGEN" "$TMP/other.key" 2>/dev/null || fail "rtbush-keygen"
"$SERVER" --config config/server.yaml --scenario tests/data/server/flat_90.yaml --mode realtime \
    --rate 1000 --lcm-url "$URL" --prefix "$P" "${rt[@]}" --key "$TMP/k.key" \
    --set timing.window_ticks=250 --set publish.TIMING=4 2>"$TMP/server4.err" &
S=$!; pids=("$S")
sleep 1.5
pin=
[ $fifo = 1 ] && pin="taskset -c 0"
out=$($pin "$CLIENT" flood "$URL" "$P" "$TMP/other.key" "${RB_CONTROL_FLOOD_RATE:-60000}" 4 \
    "${RB_CONTROL_FLOOD_S:-4}") || { echo "$out"; fail "flood: the server left RUNNING"; }
echo "  $out"
kill -TERM "$S"; wait "$S" || fail "server exit $?"
grep "signed control:" "$TMP/server4.err" || fail "no exit summary of signed control"
# the MAC checks limited to control.max_failed_verify_per_s (2000) over the ~4 s of flood (and a
# second started before it), the rest dropped unchecked
python3 - "$(grep "signed control:" "$TMP/server4.err")" <<'PY' || fail "the failed MAC checks were not limited"
import re, sys
line = sys.argv[1]
bad = int(re.search(r"bad MAC (\d+)", line).group(1))
dropped = int(re.search(r"dropped unchecked (\d+)", line).group(1))
print("  MAC checks failed %d (limit 2000 a second), dropped unchecked %d" % (bad, dropped))
sys.exit(0 if 0 < bad <= 2000 * 6 and dropped > 0 else 1)
PY
python3 - "$out" "$fifo" <<'EOF' || fail "the flood moved the tick p99"
import sys
w = sys.argv[1].split()
v = {}
for k, x in zip(w, w[1:]):  # "name value" pairs
    try:
        v[k] = float(x)
    except ValueError:
        pass
q1, f, q2 = v["quiet1_p99_us"], v["flood_p99_us"], v["quiet2_p99_us"]
sent, unauth, other = v["sent"], v["unauthenticated"], v["rate_limited_or_other"]
bound = 1.2 if sys.argv[2] == "1" else 2.0
ratio = f / max(q1, q2)
print("  compute p99: quiet %.1f / %.1f us, flooded %.1f us: x%.2f of the larger quiet (bound %.1f)"
      % (q1, q2, f, ratio, bound))
print("  %d forged envelopes sent: %d rejected as unauthenticated, %d dropped unchecked" % (
      sent, unauth, other))
assert unauth + other > 0.5 * sent, "the server saw too few of the forged envelopes"
sys.exit(0 if ratio <= bound else 1)
EOF
echo "test_control_netns.sh: ok"
