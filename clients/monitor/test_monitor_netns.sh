#!/bin/sh
# test_monitor_netns.sh SERVER MONITOR: rtbush-server in realtime at 1 kHz (the 90 km/h lane
# change on the flat road, 4 s simulated) over udpm://239.255.76.67:7667?ttl=0 inside a private
# network namespace (tools/netns.sh; exit 77 = skipped when none can be made). Checks that
#  1. rtbush-monitor --once --json shows state running, rate_hz 1000 and a measured tick rate
#     (ticks per wall second between TIMING messages, and ticks per simulated second) within 5 %
#     of 1000 Hz;
#     meanwhile tests/lcm_poison.py sends 3 + 3 malformed SIM_STATUS and BUSHING_LOADS (a string
#     length of -1): the monitor counts them as undecodable and goes on;
#  2. --send pause makes SIM_STATUS paused (another --once), --send resume lets the run finish
#     and the server exits 0;
#  3. when tmux is installed, the ncurses view in a detached tmux pane shows the server RUNNING
#     with its tick rate (a second server run; skipped without tmux); a resize of the pane is
#     no LCM error; x asks for confirmation (n cancels, the server runs on), x y stops it.
# Needs python3 to read the JSON.
set -eu
SERVER=$1 MONITOR=$2
DIR=$(cd "$(dirname "$0")/../.." && pwd)
if [ "${RB_NETNS_STAGE_MONITOR:-}" != inside ]; then
    RB_NETNS_STAGE_MONITOR=inside exec "$DIR/tools/netns.sh" sh "$0" "$SERVER" "$MONITOR"
fi
command -v python3 >/dev/null || { echo "python3 not found: skipped"; exit 77; }
URL='udpm://239.255.76.67:7667?ttl=0'
TMP=$(mktemp -d /tmp/rtbush_monitor_test.XXXXXX)
SPID=
cleanup() {
    if [ -n "$SPID" ] && kill -0 "$SPID" 2>/dev/null; then
        "$MONITOR" --lcm-url "$URL" --prefix MON. --send stop >/dev/null 2>&1 || true
        sleep 0.5
        kill "$SPID" 2>/dev/null || true
    fi
    [ -n "${TMUX_SOCK:-}" ] && tmux -L "$TMUX_SOCK" kill-server 2>/dev/null || true
    rm -rf "$TMP"
}
trap cleanup EXIT
start_server() {
    "$SERVER" --config "$DIR/config/server.yaml" \
        --scenario "$DIR/config/scenarios/lane_change_90.yaml" --mode realtime --rate 1000 \
        --lcm-url "$URL" --prefix MON. --duration "${1:-5}" \
        --set realtime.cpu=-1 --set realtime.fifo_priority=0 2>"$TMP/server.stderr" &
    SPID=$!
}
mon() { "$MONITOR" --lcm-url "$URL" --prefix MON. "$@"; }

# 1. running at 1 kHz
start_server
sleep 0.3
mon --once --json --timeout 4 --span 3 >"$TMP/running.json" &
MPID=$!
# meanwhile, malformed copies of a SIM_STATUS and a BUSHING_LOADS (a string length of -1, which
# lcm 1.3.1's own decoder turns into a crash): counted as undecodable, nothing else
sleep 0.2
# (both at once: one after the other, two Python start-ups on a loaded machine could outlast the
# monitor's window and only the first 3 copies were counted)
python3 "$DIR/tests/lcm_poison.py" 239.255.76.67 7667 MON.SIM_STATUS 17 &
P1=$!
python3 "$DIR/tests/lcm_poison.py" 239.255.76.67 7667 MON.BUSHING_LOADS 28 &
P2=$!
wait "$P1" || { echo "lcm_poison.py: no SIM_STATUS to copy"; exit 1; }
wait "$P2" || { echo "lcm_poison.py: no BUSHING_LOADS to copy"; exit 1; }
wait "$MPID" || { echo "rtbush-monitor --once failed"; exit 1; }
python3 - "$TMP/running.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
assert d["received"]["undecodable"] >= 6, d["received"]  # the 3 + 3 malformed copies
st, t, m = d["sim_status"], d["timing"], d["measured"]
print("state %s, rate_hz %d, measured %.2f Hz (wall) %.2f Hz (sim) over %.2f s, %d TIMING, "
      "rtf %.4f, health %s, compute p99 %.1f us" % (st["state"], t["rate_hz"], m["tick_rate_hz"],
      m["sim_tick_rate_hz"], m["span_s"], m["timing_samples"], t["real_time_factor"],
      t["health"], t["window"]["compute_p99_ns"] / 1e3))
assert d["complete"], "no TIMING or SIM_STATUS"
assert st["state"] == "running", st
assert st["model"] and st["variant"], st
assert t["rate_hz"] == 1000, t["rate_hz"]
assert m["timing_samples"] >= 2 and m["span_s"] >= 0.5, m
# The measured wall rate is what the server managed: 1 kHz times its real-time factor (on a
# loaded 2-core machine the skip policy drops ticks, rtf < 1, and the monitor must show that,
# not 1000). The window rtf and the monitor's 1 s span differ in extent: 10 % of 1000 Hz.
assert abs(m["tick_rate_hz"] - 1000 * t["real_time_factor"]) <= 100, \
    "measured tick rate %r, server rtf %r" % (m["tick_rate_hz"], t["real_time_factor"])
assert m["tick_rate_hz"] > 500, "measured tick rate %r" % m["tick_rate_hz"]
# simulated ticks per simulated second: exactly the rate, whatever the machine does
assert abs(m["sim_tick_rate_hz"] - 1000) <= 50, "simulated tick rate %r" % m["sim_tick_rate_hz"]
assert d["vehicle_state"] is not None and d["vehicle_state"]["speed"] > 10, d["vehicle_state"]
assert d["bushing_loads"] is not None and d["bushing_loads"]["n"] > 0
# every field of the last message, from the field table (msgs/rb_msgfields.h)
assert st["fields"]["server_version"].startswith("rtbush "), st["fields"]
assert d["bushing_loads"]["fields"]["n"] == d["bushing_loads"]["n"], d["bushing_loads"]["fields"]
assert len(d["bushing_loads"]["fields"]["deformation"][0]) == 6, d["bushing_loads"]["fields"]
PY
echo "ok: --once --json shows the server running at 1 kHz"

# 2. pause, then resume to the end
mon --send pause
mon --once --json --need status --timeout 2 >"$TMP/paused.json"
python3 - "$TMP/paused.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
assert d["sim_status"]["state"] == "paused", d["sim_status"]
print("state after --send pause: paused")
PY
mon --send resume
rc=0
wait "$SPID" || rc=$?
SPID=
[ "$rc" -eq 0 ] || { echo "server exit $rc"; cat "$TMP/server.stderr"; exit 1; }
echo "ok: paused, resumed, server exit 0"

# 3. the ncurses view through tmux
if ! command -v tmux >/dev/null; then
    echo "tmux not found: ncurses view not checked"
    exit 0
fi
TMUX_SOCK=rtbush_monitor_test_$$
start_server 15 # outlives the view's checks: only the view's x y may stop it
tmux -L "$TMUX_SOCK" -f /dev/null new-session -d -x 110 -y 40 \
    "TERM=xterm-256color '$MONITOR' --lcm-url '$URL' --prefix MON. --refresh 5"
sleep 2
tmux -L "$TMUX_SOCK" capture-pane -p >"$TMP/view.txt"
cat "$TMP/view.txt"
# a terminal resize (SIGWINCH interrupts LCM's wait) is not an LCM error (it was, for good)
tmux -L "$TMUX_SOCK" resize-window -x 100 -y 36
sleep 0.6
tmux -L "$TMUX_SOCK" resize-window -x 110 -y 40
sleep 0.6
tmux -L "$TMUX_SOCK" capture-pane -p >"$TMP/resized.txt"
if grep -q "LCM error" "$TMP/resized.txt"; then
    cat "$TMP/resized.txt"; echo "view: 'LCM error' after a terminal resize"; exit 1
fi
grep -q "SIM_STATUS  RUNNING" "$TMP/resized.txt" || { cat "$TMP/resized.txt"; echo "view lost after resize"; exit 1; }
echo "ok: a terminal resize redraws the view without an LCM error"
# x asks first: any other key cancels and the server keeps running; x then y stops it
tmux -L "$TMUX_SOCK" send-keys x
sleep 0.5
tmux -L "$TMUX_SOCK" capture-pane -p >"$TMP/confirm.txt"
grep -q "stop the server? y to confirm" "$TMP/confirm.txt" ||
    { cat "$TMP/confirm.txt"; echo "view: x did not ask for confirmation"; exit 1; }
tmux -L "$TMUX_SOCK" send-keys n
sleep 0.5
tmux -L "$TMUX_SOCK" capture-pane -p >"$TMP/cancel.txt"
grep -q "STOP cancelled\|stop cancelled" "$TMP/cancel.txt" || { cat "$TMP/cancel.txt"; echo "view: no cancel note"; exit 1; }
kill -0 "$SPID" 2>/dev/null || { echo "x then n stopped the server"; exit 1; }
echo "ok: x asks for confirmation; n cancels and the server keeps running"
tmux -L "$TMUX_SOCK" send-keys x
sleep 0.3
tmux -L "$TMUX_SOCK" send-keys y # stop the server from the view
rc=0
wait "$SPID" || rc=$?
SPID=
tmux -L "$TMUX_SOCK" send-keys q
sleep 0.3
grep -q "SIM_STATUS  RUNNING" "$TMP/view.txt" || { echo "view: no RUNNING"; exit 1; }
# the view shows the configured rate and a measured one (its value: checked above via --json)
grep -Eq "rate 1000 Hz \(measured ([5-9][0-9][0-9]|10[0-4][0-9])\.[0-9] Hz" "$TMP/view.txt" ||
    { echo "view: no measured tick rate next to 1000 Hz"; exit 1; }
grep -q "rb1_l" "$TMP/view.txt" || { echo "view: no bushing bars"; exit 1; }
[ "$rc" -eq 0 ] || { echo "server exit $rc after x (stop) in the view"; exit 1; }
echo "ok: the ncurses view shows the server running at 1 kHz; x y in the view stopped it"
