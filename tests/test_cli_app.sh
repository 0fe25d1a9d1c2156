#!/usr/bin/env bash
# test_cli_app.sh BUILD (from the source tree's top): the one command-line vocabulary (issue 14,
# issue 19 item 4; server/base/rb_opt.h) in rtbush-server, rtbush-csvpub, rtbush-logsum,
# rtbush-keygen and the benchmarks (bench_server, bench_suite, bench_wake, bench_rhs,
# bench_integrator, bench_mri). For each: --version (exit 0, version and git commit), --help
# (exit 0), an unknown option (exit 2, named), a value given as --opt=value and as --opt value
# with the same effect (a number checked in the output), a bad number (exit 2, option and value
# named).
# Then what is specific: rtbush-server's key-setting options checked where they are parsed (a
# bad --rate was reported as "<command line>: server.rate_hz: ..." without the option) and
# still applied after the configuration file; rtbush-logsum --json through jansson, valid with
# a SIM_STATUS message holding quotes and backslashes; the benchmarks' JSON valid and with the
# keys bench/bench_report.py reads. No network: the server runs over memq://.
# Before this change: no --version anywhere here, --opt=value refused by logsum and the
# benchmarks, bench_rhs exited 1 on a bad option, bench_integrator ran 0 ticks and printed -nan.
set -euo pipefail
B=$(cd "$1" && pwd)
TMP=$(mktemp -d /tmp/rtbush_cli_app.XXXXXX)
trap 'rm -rf "$TMP"' EXIT
fail() { echo "test_cli_app.sh: FAIL: $*" >&2; exit 1; }
n=0
# expect RC TEXT CMD...: exit status RC and TEXT (fixed string) in stdout or stderr
expect() {
    local want=$1 text=$2 rc=0; shift 2
    timeout 120 "$@" >"$TMP/out" 2>"$TMP/err" || rc=$?
    [ "$rc" -eq "$want" ] || { cat "$TMP/out" "$TMP/err" >&2; fail "$*: exit $rc, expected $want"; }
    grep -qF -- "$text" "$TMP/out" "$TMP/err" \
        || { cat "$TMP/out" "$TMP/err" >&2; fail "$*: no '$text'"; }
    n=$((n + 1))
}
SRV=$B/server/app/rtbush-server CSVPUB=$B/server/app/rtbush-csvpub LOGSUM=$B/server/app/rtbush-logsum
KEYGEN=$B/rtbush-keygen

echo "-- every program: --version, --help, an unknown option"
for p in "$SRV" "$CSVPUB" "$LOGSUM" "$KEYGEN" "$B/bench_server" "$B/bench_suite" "$B/bench_wake" \
         "$B/bench_rhs" "$B/bench_integrator" "$B/bench_mri"; do
    name=$(basename "$p")
    expect 0 "$name " "$p" --version
    grep -qE "^$name [0-9]+\.[0-9]+\.[0-9]+ \(git ([0-9a-f]{12}(-dirty)?|unknown)\)$" "$TMP/out" \
        || fail "$name --version: '$(cat "$TMP/out")'"
    expect 0 "usage: $name" "$p" --help
    grep -qF -- "--version" "$TMP/out" || fail "$name --help lists no --version"
    expect 2 "unknown or ambiguous option '--no-such-option'" "$p" --no-such-option
    grep -qF "try '$name --help'" "$TMP/err" || fail "$name: no pointer to --help"
done

echo "-- rtbush-server"
SC=config/scenarios/lane_change_90.yaml
run_srv=("$SRV" --scenario "$SC" --mode asfast --lcm-url memq:// --no-rt --duration 0.05)
# --opt=value and --opt value: the rate reaches the timing report (period 4 ms at 250 Hz)
expect 0 "at 250 Hz" "${run_srv[@]}" --rate=250 --timing-report="$TMP/t1.json"
expect 0 "at 250 Hz" "${run_srv[@]}" --rate 250 --timing-report "$TMP/t2.json"
for f in t1 t2; do
    python3 -c "import json,sys; r=json.load(open(sys.argv[1])); assert r['period_ns'] == 4000000, r['period_ns']; assert r['total']['ticks'] == 12, r['total']['ticks']" "$TMP/$f.json" \
        || fail "timing report $f: not 12 ticks at 250 Hz"
done
# a bad number names the option and the value (exit 2 before anything is opened)
expect 2 "--rate '0': key 'server.rate_hz': expected an integer in [1, 100000] (got '0')" "$SRV" --rate 0
expect 2 "--rate 'x': key 'server.rate_hz': expected a number (got 'x')" "$SRV" --rate=x
expect 2 "--duration '-1'" "$SRV" --duration=-1
expect 2 "--set 'server.rate_hz': expected KEY=VALUE" "$SRV" --set server.rate_hz
expect 2 "--set 'no.such=1': unknown key 'no.such'" "$SRV" --set no.such=1
expect 2 "unexpected argument 'extra'" "$SRV" extra
# options override the configuration file whatever their order (--config given last)
printf 'server:\n  rate_hz: 100\n  mode: asfast\n' >"$TMP/c.yaml"
expect 0 "at 500 Hz" "${run_srv[@]}" --rate 500 --config "$TMP/c.yaml"
expect 0 "at 100 Hz" "${run_srv[@]}" --config="$TMP/c.yaml"
# the last of two settings of one key wins, as before (--set and its named option alike)
expect 0 "at 200 Hz" "${run_srv[@]}" --rate 50 --set server.rate_hz=200
# --speed-kmh: server.initial_speed_kmh (--speed is a playback factor elsewhere)
expect 2 "--speed-kmh '-5': key 'server.initial_speed_kmh': expected a number in [0, 1000] (got '-5')" "$SRV" --speed-kmh -5
# and --speed, an abbreviation of --speed-kmh to getopt_long, is refused, not taken for km/h
expect 2 "--speed '20': the server has no playback factor; an initial speed is --speed-kmh KMH" \
    "$SRV" --speed 20
expect 2 "--speed-kmh '-5'" "$SRV" --speed-kmh=-5
# a prefix of a long name is refused (rb_opt), naming the option it would have meant
expect 2 "unknown option '--speed-km' (did you mean --speed-kmh?)" "$SRV" --speed-km=5

echo "-- rtbush-csvpub"
CSV=config/inputs/lane_change_90.csv
expect 0 "rows, 0.000 .. 1.000 s, checked" "$CSVPUB" --check --until=1 "$CSV"
rows1=$(sed -n 's/.*: \([0-9]*\) rows.*/\1/p' "$TMP/err")
expect 0 "rows, 0.000 .. 1.000 s, checked" "$CSVPUB" --check --until 1 "$CSV"
rows2=$(sed -n 's/.*: \([0-9]*\) rows.*/\1/p' "$TMP/err")
[ "$rows1" = 101 ] && [ "$rows2" = 101 ] || fail "csvpub --until 1: $rows1 and $rows2 rows, expected 101"
expect 2 "--speed expects a number above 0 and at most 1e+06 (got '0')" "$CSVPUB" --speed=0 "$CSV"
expect 2 "--seq0 expects an integer (got '1.5')" "$CSVPUB" --seq0 1.5 "$CSV"
expect 2 "missing argument" "$CSVPUB" --check
expect 2 "unexpected argument" "$CSVPUB" --check "$CSV" "$CSV"

# csvpub reads its CSV with rb_inputs_load_csv, the reader of rtbush-replay and rtbush-batch:
# each file is accepted by all three or refused by all three (issue 14 Low: "csvpub, replay and
# batch accept different CSVs"; before, csvpub accepted an unknown column and lines of up to 4095
# characters, and refused a file without steering_wheel_angle, which the others accept)
mk() { printf "$2" >"$TMP/c_$1.csv"; }
mk good 'time,steering_wheel_angle,throttle,brake\n0,0,0.1,0\n0.5,0.01,0.2,0\n1,0.02,0.3,0\n'
mk comments '# a comment\n\ntime,steering_wheel_angle\n# another\n0,0\n1,0.1\n'
mk crlf 'time,steering_wheel_angle\r\n0,0\r\n1,0.1\r\n'
mk no_steer 'time,throttle\n0,0\n1,0.5\n'
mk extra_col 'time,steering_wheel_angle,extra\n0,0,1\n1,0.1,2\n'
mk no_time 'steering_wheel_angle\n0\n0.1\n'
mk twice 'time,time\n0,0\n1,1\n'
mk nan 'time,steering_wheel_angle\n0,0\n1,nan\n'
mk text 'time,steering_wheel_angle\n0,0\n1,abc\n'
mk back 'time,steering_wheel_angle\n0,0\n1,0.1\n1,0.2\n'
mk throttle 'time,steering_wheel_angle,throttle\n0,0,0\n1,0,1.5\n'
mk fields 'time,steering_wheel_angle\n0,0\n1\n'
mk empty 'time,steering_wheel_angle\n'
mk nul 'time,steering_wheel_angle\n0,0\n1,0\0\n'
python3 -c "print('time,steering_wheel_angle'); print('0,' + '0' * 2000); print('1,0')" >"$TMP/c_long.csv"
printf '\xff\xfet\x00i\x00' >"$TMP/c_utf16.csv"
sed "s#\.\./#$PWD/config/#g" "$SC" >"$TMP/scen_base.yaml"
for c in good comments crlf no_steer extra_col no_time twice nan text back throttle fields empty \
         nul long utf16; do
    f=$TMP/c_$c.csv
    rp=0; "$B/clients/replay/rtbush-replay" --check "$f" >/dev/null 2>"$TMP/rp.err" || rp=$?
    cp=0; "$CSVPUB" --check "$f" >/dev/null 2>"$TMP/cp.err" || cp=$?
    sed "s#inputs: .*#inputs: $f#" "$TMP/scen_base.yaml" >"$TMP/scen_$c.yaml"
    bt=0; "$B/rtbush-batch" "$TMP/scen_$c.yaml" --variant ideal --duration 0.01 >/dev/null \
        2>"$TMP/bt.err" || bt=$?
    echo "  $c: replay $rp, csvpub $cp, batch $bt"
    [ "$rp" = "$cp" ] || fail "$c.csv: rtbush-replay --check exit $rp, rtbush-csvpub --check exit $cp ($(cat "$TMP/cp.err"))"
    [ $((rp == 0)) = $((bt == 0)) ] || fail "$c.csv: rtbush-replay exit $rp, rtbush-batch exit $bt"
    case $c in good | comments | crlf | no_steer) [ "$cp" = 0 ] || fail "$c.csv refused" ;;
    *) [ "$cp" = 2 ] || fail "$c.csv: csvpub exit $cp, expected 2"
       [ "$(head -1 "$TMP/cp.err")" = "$(head -1 "$TMP/rp.err")" ] \
           || fail "$c.csv: csvpub says '$(head -1 "$TMP/cp.err")', replay '$(head -1 "$TMP/rp.err")'" ;;
    esac
    n=$((n + 1))
done
expect 2 "c_extra_col.csv:1:1: unknown column 'extra'" "$CSVPUB" --check "$TMP/c_extra_col.csv"
expect 0 "3 rows, 0.000 .. 1.000 s, checked" "$CSVPUB" --check "$TMP/c_good.csv"
# drive_torque folded into throttle as rtbush-replay does, the row's line named
printf 'time,steering_wheel_angle,throttle,drive_torque\n0,0,0.5,0\n# c\n1,0,0.5,150\n' >"$TMP/c_tq.csv"
expect 2 "c_tq.csv:4: field drive_torque: throttle + drive_torque / 200 = 1.25 outside 0..1" \
    "$CSVPUB" --check "$TMP/c_tq.csv"
expect 0 "2 rows" "$CSVPUB" --check --max-drive-torque=400 "$TMP/c_tq.csv"

echo "-- rtbush-keygen"
expect 0 "wrote $TMP/k.key (mode 0600)" "$KEYGEN" "$TMP/k.key"
[ "$(stat -c %a "$TMP/k.key")" = 600 ] && [ "$(tr -d '\n' <"$TMP/k.key" | wc -c)" = 64 ] \
    || fail "keygen: not a 0600 key of 64 digits"
expect 1 "never overwritten" "$KEYGEN" "$TMP/k.key"
expect 2 "missing argument" "$KEYGEN"
expect 2 "unexpected argument" "$KEYGEN" "$TMP/a" "$TMP/b"

echo "-- rtbush-logsum"
"$B/clients/replay/test_replay_lockstep" --duration 0.2 --record "$TMP/run.lcmlog" \
    >"$TMP/lockstep.out" 2>&1 || { cat "$TMP/lockstep.out"; fail "test_replay_lockstep"; }
expect 1 "at least 100000 expected" "$LOGSUM" --prefix=RP. --min-states=100000 "$TMP/run.lcmlog"
expect 1 "at least 100000 expected" "$LOGSUM" --prefix RP. --min-states 100000 "$TMP/run.lcmlog"
expect 0 "last SIM_STATUS" "$LOGSUM" --prefix RP. --min-states 2 "$TMP/run.lcmlog"
expect 2 "--min-states expects an integer from 0 to 9e+18 (got '-1')" "$LOGSUM" --min-states=-1 x
expect 2 "--check-inputs needs 2 logs (got 1)" "$LOGSUM" --check-inputs "$TMP/run.lcmlog"
expect 2 "one log expected (got 2)" "$LOGSUM" "$TMP/run.lcmlog" "$TMP/run.lcmlog"
# --json: the summary through jansson; the last SIM_STATUS message made to hold quotes and
# backslashes (tests/io/status_message_log.py rewrites it in a copy of the log)
msg='a "quoted" scenario\name \" with \\ backslashes'
python3 tests/io/status_message_log.py "$TMP/run.lcmlog" "$TMP/quote.lcmlog" RP. "$msg"
expect 0 "last SIM_STATUS" "$LOGSUM" --prefix RP. --json "$TMP/s.json" "$TMP/quote.lcmlog"
grep -qF -- "$msg" "$TMP/out" || fail "logsum: the rewritten message is not the last SIM_STATUS"
python3 - "$TMP/s.json" "$msg" "$TMP/out" <<'EOF' || fail "logsum --json"
import json, re, sys
j = json.load(open(sys.argv[1]))
assert j["last_status"]["message"] == sys.argv[2], j["last_status"]
text = open(sys.argv[3]).read()
counts = re.search(r"(\d+) VEHICLE_STATE, (\d+) BUSHING_LOADS, (\d+) TIMING", text).groups()
c = j["counts"]
assert (c["vehicle_state"], c["bushing_loads"], c["timing"]) == tuple(map(int, counts)), (c, counts)
assert c["vehicle_state"] >= 100, c  # 0.2 s at 500 Hz
ay = float(re.search(r"peak lateral acceleration ([-+0-9.]+) m/s\^2", text).group(1))
assert abs(j["peak_lateral_acceleration"]["value_m_s2"] - ay) < 1e-3, (j, ay)
assert j["ok"] is True and j["damaged_events"] == 0 and j["prefix"] == "RP."
print("logsum --json: %d states, ay %.3f, message %r" % (c["vehicle_state"], ay, j["last_status"]["message"]))
EOF
# a message that is not UTF-8 (jansson refuses it): the byte written as '?', the key kept
python3 tests/io/status_message_log.py "$TMP/run.lcmlog" "$TMP/latin1.lcmlog" RP. "$(printf 'caf\351')"
expect 0 "last SIM_STATUS" "$LOGSUM" --prefix RP. --json "$TMP/l.json" "$TMP/latin1.lcmlog"
python3 -c "import json,sys; m=json.load(open(sys.argv[1]))['last_status']['message']; assert m == 'caf?', m" \
    "$TMP/l.json" || fail "logsum --json: a Latin-1 message"
expect 2 "--csv and --json summarise one log" "$LOGSUM" --check-inputs --json x a b

echo "-- benchmarks"
expect 2 "--seconds expects a number above 0 and at most 3600 (got '0')" "$B/bench_wake" --seconds=0
expect 2 "--only 'rhs,bogus': 'bogus' is not one of rhs, tick, rate, scaling" "$B/bench_suite" --only rhs,bogus
expect 2 "--json needs a value" "$B/bench_server" --json
expect 2 "--reps expects an integer from 1 to 1e+08 (got '0')" "$B/bench_rhs" --reps=0
expect 2 "--variant expects one of 'ideal', 'bushing', 'compliant' (got 'rigid')" "$B/bench_rhs" --variant rigid
expect 2 "TICKS expects an integer from 1 to 1e+08 (got '0')" "$B/bench_integrator" 0
expect 2 "--ticks expects an integer from 1 to 1e+08 (got 'x')" "$B/bench_integrator" --ticks=x
expect 0 "rkc2" "$B/bench_integrator" --ticks=20
[ "$(grep -c -E '^(zonneveld_5_3_4|rk4|dormand_prince|rkc1|rkc2) ' "$TMP/out")" = 10 ] \
    || fail "bench_integrator --ticks=20: not 10 table rows"
! grep -q nan "$TMP/out" || fail "bench_integrator: nan in $(cat "$TMP/out")"
expect 0 "bushing    cpu p50" "$B/bench_rhs" --variant=bushing --reps 3 --block=2
[ "$(grep -c 'cpu p50' "$TMP/out")" = 1 ] || fail "bench_rhs --variant=bushing: not one variant"
expect 0 "right-hand side per variant" "$B/bench_suite" --quick --only=rhs --json "$TMP/suite.json"
expect 0 "loop wake latency" "$B/bench_wake" --seconds=0.05 --json="$TMP/wake.json"
python3 - "$TMP/suite.json" "$TMP/wake.json" <<'EOF' || fail "benchmark JSON"
import json, sys
s = json.load(open(sys.argv[1]))
assert s["mode"] == "quick" and set(s) == {"mode", "rhs", "loadavg_start", "loadavg_end", "wall_s"}, list(s)
for v in ("ideal", "bushing", "compliant"):
    r = s["rhs"][v]
    assert r["whole"]["n"] == 3000 and r["whole"]["p50_us"] > 0, r["whole"]
    assert set(r) >= {"bodies", "ny", "kinematics", "bushings", "rest_p50_us"}, list(r)
assert s["rhs"]["bushing"]["bushings"]["p50_us"] > 0 and s["rhs"]["ideal"]["bodies"] > 0
w = json.load(open(sys.argv[2]))
assert w["seconds_per_case"] == 0.05 and len(w["cases"]) in (9, 18), (w["seconds_per_case"], len(w["cases"]))
c = w["cases"][0]
assert c["rate_hz"] == 1000 and c["scheduling"] == "SCHED_OTHER", c
# n counts the ticks that slept (a loaded machine may leave none): at most 0.05 s x the rate
assert all(0 <= c["n"] <= 0.05 * c["rate_hz"] for c in w["cases"]), [c["n"] for c in w["cases"]]
assert isinstance(w["sched_fifo_message"], str)
print("bench JSON: rhs bushing whole p50 %.3f us; %d wake cases" % (s["rhs"]["bushing"]["whole"]["p50_us"], len(w["cases"])))
EOF
echo "test_cli_app.sh: ok ($n checks)"
