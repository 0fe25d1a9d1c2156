#!/bin/sh
# test_driver_cli.sh DRIVER SRC: rtbush-driver's command line (the one vocabulary of rb_opt.h)
# and its JSON report, in-process and over memq:// only (no network):
#   - --help and --version exit 0 (the version names the git commit); an unknown option, a bad
#     number (--speed-kmh=abc, --speed-kmh -5) or options that exclude each other exit 2 with
#     the option and the value named;
#   - --json is written through jansson: a track whose name holds a quote and a backslash gives
#     valid JSON with the name intact (printf wrote `"iso "3888" \ 2"`, which no parser reads),
#     the keys and values of the report as before (60 km/h on ISO 3888-2 passes, 0 cones);
#   - runtime failures exit 1 (they exited 2, the usage code): an output that cannot be
#     written (naming the file), no VEHICLE_STATE on the bus.
set -u
D=$1 SRC=$2
TMP=$(mktemp -d /tmp/rtbush_driver_cli.XXXXXX)
trap 'rm -rf "$TMP"' EXIT
fail() { echo "FAIL: $*"; [ -f "$TMP/err" ] && sed 's/^/  | /' "$TMP/err"; exit 1; }
status() { rc=0; "$@" >"$TMP/out" 2>"$TMP/err" || rc=$?; echo "$rc"; }
SC="$SRC/clients/driver/flat_driver.yaml" TR="$SRC/clients/driver/iso3888_2.yaml"

[ "$(status "$D" --help)" -eq 0 ] || fail "--help"
grep -q -- "--find-max-speed" "$TMP/out" || fail "--help lacks --find-max-speed"
[ "$(status "$D" --version)" -eq 0 ] || fail "--version"
grep -Eq "^rtbush-driver [0-9][^ ]* \(git [^)]+\)$" "$TMP/out" || fail "--version: $(cat "$TMP/out")"
[ "$(status "$D" --no-such-option)" -eq 2 ] || fail "--no-such-option not exit 2"
grep -q -- "'--no-such-option'" "$TMP/err" || fail "--no-such-option not named"
[ "$(status "$D" --speed-kmh=abc)" -eq 2 ] || fail "--speed-kmh=abc not exit 2"
grep -q -- "--speed-kmh expects a number from 0 to 1000 (got 'abc')" "$TMP/err" || fail "--speed-kmh=abc message"
[ "$(status "$D" --speed-kmh -5)" -eq 2 ] || fail "--speed-kmh -5 not exit 2"
[ "$(status "$D" --find-max-speed)" -eq 2 ] || fail "--find-max-speed without --scenario"
grep -q -- "--find-max-speed needs --scenario" "$TMP/err" || fail "--find-max-speed message"
[ "$(status "$D" --scenario "$SC" --find-max-speed --min-kmh 50 --max-kmh 40)" -eq 2 ] ||
    fail "--min-kmh > --max-kmh"
[ "$(status "$D" --track "$TMP/none.yaml")" -eq 2 ] || fail "a missing track file: not 2"
echo "ok: --help, --version, usage errors exit 2 naming the option and value"

# a track name with a quote and a backslash (YAML "iso \"3888\" \\ 2")
sed 's/name: iso3888-2/name: "iso \\"3888\\" \\\\ 2"/' "$TR" >"$TMP/quoted.yaml"
grep -q 'name: "iso \\"3888\\" \\\\ 2"' "$TMP/quoted.yaml" || fail "quoted track not made"
[ "$(status "$D" --scenario "$SC" --track "$TMP/quoted.yaml" --speed-kmh 60 \
      --json="$TMP/q.json")" -eq 0 ] || fail "in-process run with --json=FILE"
[ "$(status "$D" --scenario "$SC" --track "$TMP/quoted.yaml" --speed-kmh 60 --json -)" -eq 0 ] ||
    fail "in-process run with --json -"
python3 - "$TMP/q.json" "$TMP/out" <<'PY' || fail "JSON report"
import json, sys
a = json.load(open(sys.argv[1]))
text = open(sys.argv[2]).read()
b = json.loads(text[text.index("{"):])  # the summary line, then the report
assert a == b, (a, b)
assert list(a) == ["track", "variant", "result"], list(a)
assert a["track"] == 'iso "3888" \\ 2', a["track"]
assert a["variant"] == ""
r = a["result"]
assert list(r) == ["target_speed_kmh", "entry_speed_kmh", "exit_speed_kmh", "cones_hit",
                   "edge_violations", "max_lateral_excess_m", "max_steering_wheel_angle_rad",
                   "completed", "passed", "time_s"], list(r)
assert r["passed"] is True and r["completed"] is True and r["cones_hit"] == 0, r
assert r["target_speed_kmh"] == 60.0 and abs(r["entry_speed_kmh"] - 60.0) < 1.0, r
assert r["entry_speed_kmh"] == round(r["entry_speed_kmh"], 3)  # 3 decimals, as before
assert 4.0 < r["time_s"] < 8.0, r
print("ok: --json: valid JSON with the quoted track name %r, entry %.3f km/h, %d cones, time %.3f s"
      % (a["track"], r["entry_speed_kmh"], r["cones_hit"], r["time_s"]))
PY

# runtime failures: 1, the file named
[ "$(status "$D" --scenario "$SC" --track "$TR" --json "$TMP/no/such/dir/r.json")" -eq 1 ] ||
    fail "--json into a missing directory: not exit 1"
grep -q "$TMP/no/such/dir/r.json" "$TMP/err" || fail "--json failure does not name the file"
[ "$(status "$D" --scenario "$SC" --track "$TR" --trace "$TMP/no/such/dir/t.csv")" -eq 1 ] ||
    fail "--trace into a missing directory: not exit 1"
[ "$(status "$D" --lcm-url memq:// --track "$TR" --timeout-s 0.3)" -eq 1 ] ||
    fail "no VEHICLE_STATE: not exit 1"
grep -q "no CAR1.VEHICLE_STATE received" "$TMP/err" || fail "no-state message"
echo "ok: runtime failures exit 1 (an unwritable --json / --trace named, no state on the bus)"
