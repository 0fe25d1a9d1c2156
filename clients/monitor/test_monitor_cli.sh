#!/bin/sh
# test_monitor_cli.sh MONITOR: rtbush-monitor's options and exit statuses, and the --once and
# --send paths over memq:// (in-process, no network): --help 0, bad options 2, --once with
# nothing on the bus 3 with a valid JSON snapshot of nulls, --send 0.
set -u
M=$1
fail=0
check() { # check WANT_RC DESCRIPTION CMD...
    want=$1 what=$2
    shift 2
    "$@" >/tmp/rtbush_monitor_cli.$$ 2>&1
    rc=$?
    if [ "$rc" -ne "$want" ]; then
        echo "FAIL: $what: exit $rc, want $want"; sed 's/^/  | /' /tmp/rtbush_monitor_cli.$$
        fail=1
    else
        echo "ok: $what (exit $rc)"
    fi
}
check 0 "--help" "$M" --help
check 0 "-h" "$M" -h
check 2 "unknown option" "$M" --bogus
check 2 "missing value" "$M" --lcm-url
check 2 "bad --send command" "$M" --send jump
check 2 "--send set_scenario without --argument" "$M" --send set_scenario
check 2 "--argument without set_scenario" "$M" --send pause --argument x.yaml
check 2 "--json without --once" "$M" --json
check 2 "--once with --send" "$M" --once --send pause
check 2 "bad --timeout" "$M" --once --timeout -1
check 2 "bad --timeout text" "$M" --once --timeout 1s
check 2 "bad --refresh" "$M" --refresh 0
check 2 "bad --need" "$M" --once --need all
check 1 "unusable LCM URL" "$M" --lcm-url nosuch:// --once --timeout 0.1
for c in start pause resume reset stop; do
    check 0 "--send $c over memq://" "$M" --lcm-url memq:// --prefix T. --send "$c"
done
check 0 "--send set_scenario over memq://" "$M" --lcm-url=memq:// --send set_scenario --argument a.yaml
"$M" --help | grep -q -- '--send' || { echo "FAIL: --help does not document --send"; fail=1; }
# the one command-line vocabulary (rb_opt.h): --version names the git commit, --opt=value, the
# option and value named in the error, and the empty prefix still means channels without one
check 0 "--version" "$M" --version
grep -Eq "^rtbush-monitor [0-9][^ ]* \(git [^)]+\)$" /tmp/rtbush_monitor_cli.$$ ||
    { echo "FAIL: --version text"; fail=1; }
check 2 "--timeout=abc" "$M" --once --timeout=abc
grep -q -- "--timeout expects a number from 0 to 3600 (got 'abc')" /tmp/rtbush_monitor_cli.$$ ||
    { echo "FAIL: --timeout=abc message"; fail=1; }
check 2 "--need=all" "$M" --once --need=all
grep -q -- "--need expects one of 'status', 'timing', 'both' (got 'all')" /tmp/rtbush_monitor_cli.$$ ||
    { echo "FAIL: --need=all message"; fail=1; }
check 0 "--send=pause --prefix= (no prefix)" "$M" --lcm-url memq:// --prefix= --send=pause
grep -q "on SIM_CONTROL$" /tmp/rtbush_monitor_cli.$$ || { echo "FAIL: empty prefix"; fail=1; }
out=$("$M" --lcm-url memq:// --once --json --timeout 0.2 2>/dev/null)
rc=$?
[ "$rc" -eq 3 ] || { echo "FAIL: --once on an empty bus: exit $rc, want 3"; fail=1; }
if command -v python3 >/dev/null; then
    echo "$out" | python3 -c '
import json, sys
d = json.load(sys.stdin)
assert d["complete"] is False and d["timing"] is None and d["sim_status"] is None, d
assert d["measured"]["tick_rate_hz"] is None
print("ok: --once --json on an empty bus is valid JSON with nulls")' || fail=1
fi
# --json=FILE (--json FILE of the other tools; --json alone stays standard output): the same
# snapshot into the file; a file that cannot be made or written exits 1 naming it (a full
# device: the write is checked), as does a standard output that cannot be written
tmpj=/tmp/rtbush_monitor_cli_json.$$
"$M" --lcm-url memq:// --once --json="$tmpj" --timeout 0.1 2>/dev/null
rc=$?
[ "$rc" -eq 3 ] || { echo "FAIL: --json=FILE on an empty bus: exit $rc, want 3"; fail=1; }
if command -v python3 >/dev/null; then
    python3 -c '
import json, sys
d = json.load(open(sys.argv[1]))
assert d["complete"] is False and d["timing"] is None and d["lcm_url"] == "memq://", d
print("ok: --json=FILE writes the snapshot into FILE")' "$tmpj" || fail=1
fi
rm -f "$tmpj"
check 1 "--json=FILE in a missing directory" "$M" --lcm-url memq:// --once --json=/nonexistent/dir/x.json --timeout 0.1
grep -q "cannot write /nonexistent/dir/x.json" /tmp/rtbush_monitor_cli.$$ || { echo "FAIL: not named"; fail=1; }
check 1 "--json=/dev/full" "$M" --lcm-url memq:// --once --json=/dev/full --timeout 0.1
grep -q "writing /dev/full failed: No space left on device" /tmp/rtbush_monitor_cli.$$ ||
    { echo "FAIL: /dev/full not named"; fail=1; }
rc=0; "$M" --lcm-url memq:// --once --json --timeout 0.1 >/dev/full 2>/tmp/rtbush_monitor_cli.$$ || rc=$?
[ "$rc" -eq 1 ] && grep -q "writing standard output failed" /tmp/rtbush_monitor_cli.$$ ||
    { echo "FAIL: --json > /dev/full: exit $rc"; fail=1; }
check 2 "--json= (empty)" "$M" --once --json=
out=$("$M" --lcm-url memq:// --once --timeout 0.1 2>/dev/null)
echo "$out" | grep -q "TIMING  (none received)" || { echo "FAIL: text snapshot"; fail=1; }
rm -f /tmp/rtbush_monitor_cli.$$
exit $fail
