#!/bin/sh
# test_closedloop_cli.sh CLOSEDLOOP SRC: rtbush-closedloop's command line (rb_opt.h) and its JSON
# report (in process, memq://: no network):
#   - --help, --version; no --scenario, --min-kmh > --max-kmh and a missing track exit 2; so do
#     a road run's bad --lane, --road-id and .xodr (named at its line);
#   - --json is written through jansson: a track whose name holds a quote and a backslash gives
#     valid JSON with the name intact, the keys and values of the report (60 km/h on ISO 3888-2
#     passes, 0 cones), the same on stdout (--json -);
#   - runtime failures exit 1, naming the file: an unwritable --json or --trace.
set -u
D=$1 SRC=$2
TMP=$(mktemp -d /tmp/rtbush_closedloop_cli.XXXXXX)
trap 'rm -rf "$TMP"' EXIT
fail() { echo "FAIL: $*"; [ -f "$TMP/err" ] && sed 's/^/  | /' "$TMP/err"; exit 1; }
status() { rc=0; "$@" >"$TMP/out" 2>"$TMP/err" || rc=$?; echo "$rc"; }
SC="$SRC/clients/driver/flat_driver.yaml" TR="$SRC/clients/driver/iso3888_2.yaml"

[ "$(status "$D" --help)" -eq 0 ] || fail "--help"
grep -q -- "--find-max-speed" "$TMP/out" || fail "--help lacks --find-max-speed"
[ "$(status "$D" --version)" -eq 0 ] || fail "--version"
grep -Eq "^rtbush-closedloop [0-9][^ ]* \(git [^)]+\)$" "$TMP/out" || fail "--version: $(cat "$TMP/out")"
[ "$(status "$D" --track "$TR")" -eq 2 ] || fail "no --scenario: not 2"
grep -q -- "--scenario FILE is required" "$TMP/err" || fail "no --scenario: message"
[ "$(status "$D" --scenario "$SC" --find-max-speed --min-kmh 50 --max-kmh 40)" -eq 2 ] ||
    fail "--min-kmh > --max-kmh"
[ "$(status "$D" --scenario "$SC" --track "$TMP/none.yaml")" -eq 2 ] || fail "a missing track file: not 2"
grep -q "$TMP/none.yaml" "$TMP/err" || fail "a missing track file: not named"
# a lane of an OpenDRIVE road (docs/roads.md "Following a lane"): --lane on a scenario with no
# .xodr road, an unknown --road-id, a lane the road does not have, a malformed .xodr exit 2
CR="$SRC/config/scenarios/country_road_80.yaml" X="$SRC/config/roads/country_road.xodr"
[ "$(status "$D" --scenario "$SC" --lane -1)" -eq 2 ] || fail "--lane on a flat scenario: not 2"
grep -q "needs a scenario with road: FILE.xodr" "$TMP/err" || fail "--lane on a flat road: message"
[ "$(status "$D" --scenario "$CR" --road "$X" --road-id 9)" -eq 2 ] || fail "--road-id 9: not 2"
grep -q "no road '9'" "$TMP/err" || fail "--road-id 9: message"
[ "$(status "$D" --scenario "$CR" --road "$X" --lane -3)" -eq 2 ] || fail "--lane -3: not 2"
grep -q "has no lane -3" "$TMP/err" || fail "--lane -3: message"
printf '<OpenDRIVE>\n<header revMajor="1" revMinor="7"/>\n<road id="1"/>\n</OpenDRIVE>\n' >"$TMP/bad.xodr"
[ "$(status "$D" --scenario "$CR" --road "$TMP/bad.xodr")" -eq 2 ] || fail "bad .xodr: not 2"
grep -q "bad.xodr:3:" "$TMP/err" || fail "bad .xodr: not named at its line"
echo "ok: --help, --version, usage errors exit 2"

# a track name with a quote and a backslash (YAML "iso \"3888\" \\ 2")
sed 's/name: iso3888-2/name: "iso \\"3888\\" \\\\ 2"/' "$TR" >"$TMP/quoted.yaml"
grep -q 'name: "iso \\"3888\\" \\\\ 2"' "$TMP/quoted.yaml" || fail "quoted track not made"
[ "$(status "$D" --scenario "$SC" --track "$TMP/quoted.yaml" --speed-kmh 60 \
      --json="$TMP/q.json")" -eq 0 ] || fail "run with --json=FILE"
[ "$(status "$D" --scenario "$SC" --track "$TMP/quoted.yaml" --speed-kmh 60 --json -)" -eq 0 ] ||
    fail "run with --json -"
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
grep -q "$TMP/no/such/dir/t.csv" "$TMP/err" || fail "--trace failure does not name the file"
echo "ok: runtime failures exit 1 (an unwritable --json / --trace named)"
