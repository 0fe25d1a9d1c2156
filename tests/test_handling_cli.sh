#!/usr/bin/env bash
# rtbush-handling's command line: exit codes (2 usage, 1 bad input, 3 a criterion failed, 0
# passed) and the JSON it writes (jansson; read back here with python3's json).
#   tests/test_handling_cli.sh PATH/TO/rtbush-handling
set -euo pipefail
EXE=${1:?usage: test_handling_cli.sh RTBUSH_HANDLING}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
fail() { echo "test_handling_cli: $*" >&2; exit 1; }
expect() { # CODE ARGS...: run and check the exit code
    local want=$1; shift
    set +e
    "$EXE" "$@" >"$OUT/stdout" 2>"$OUT/stderr"
    local rc=$?
    set -e
    [ "$rc" -eq "$want" ] || { cat "$OUT/stdout" "$OUT/stderr" >&2; fail "$* -> exit $rc, expected $want"; }
}
expect 2                                            # no test file
expect 2 --no-such-option config/handling/ride.yaml
expect 2 --variant                                  # option without its value
expect 0 --help
expect 0 --version
grep -qE "^rtbush-handling [0-9][^ ]* \(git [0-9a-f]+(-dirty)?\)$" "$OUT/stdout" ||
    fail "--version: $(cat "$OUT/stdout")"
expect 2 --variant=ideal                            # options but no test file
grep -q "missing argument" "$OUT/stderr" || fail "no test file: $(cat "$OUT/stderr")"
expect 2 --quiet=1 config/handling/ride.yaml        # a flag given a value
grep -q "takes no value" "$OUT/stderr" || fail "--quiet=1: $(cat "$OUT/stderr")"
expect 1 tests/data/handling/bad_number.yaml --out="$OUT"
grep -q "bad_number.yaml:5:14: .*speed_kmh" "$OUT/stderr" || fail "bad_number: no file:line:col"
expect 1 tests/data/handling/unknown_result.yaml --variant ideal --out "$OUT"
grep -q "unknown_result.yaml:7:5: criterion 'stopping_distance'" "$OUT/stderr" ||
    fail "unknown_result: no file:line:col"
expect 1 config/handling/step_steer_90.yaml --variant rigid --out "$OUT"
grep -q "unknown variant 'rigid'" "$OUT/stderr" || fail "--variant rigid: no message"
expect 1 config/handling/step_steer_90.yaml --vehicle /nonexistent.yaml --out "$OUT"
# a criterion the ideal car cannot meet: exit 3, the failure in the JSON
# a vehicle path longer than the 511 characters kept is refused, not cut (a cut path could name
# another file that exists)
LONG="$OUT/long.yaml"
sed "s|vehicle: ../vehicles/paper_car.yaml|vehicle: $(printf 'x%.0s' $(seq 600))/paper_car.yaml|" \
    config/handling/braking_100.yaml >"$LONG"
expect 1 "$LONG" --out "$OUT"
grep -q "long.yaml:7:[0-9]*: .*key 'vehicle': the path is longer than 511 characters" \
    "$OUT/stderr" || fail "a vehicle path over 511 characters: $(cat "$OUT/stderr")"
expect 3 tests/data/handling/must_fail.yaml --out "$OUT"
python3 - "$OUT/must_fail.ideal.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
assert j["passed"] is False, j
f = j["failed"]["yaw_rate_response_time"]
# the ideal car's 90 % time is 0.156 s (test_handling): outside 0..0.1, within 10 ms of it
assert abs(f["value"] - 0.156) < 0.01 and f["high"] == 0.1, f
PY
# the real step steer passes, and its JSON carries the ISO 7401 values
expect 0 config/handling/step_steer_90.yaml --variant ideal --out "$OUT"
python3 - "$OUT/step_steer_90.ideal.json" "$OUT/step_steer_90.ideal.csv" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
r = j["results"]
assert j["passed"] is True and j["variant"] == "ideal" and j["kind"] == "step_steer", j
assert abs(r["steady_lateral_acceleration"] - 4.0) < 0.04, r
assert abs(r["yaw_rate_response_time"] - 0.156) < 0.01, r
lines = open(sys.argv[2]).read().splitlines()
assert lines[0].startswith("t,x,y,yaw,V"), lines[0]
assert len(lines) > 3000, len(lines)   # every tick of 0.5 + 0.1 + 3 s
PY
echo "test_handling_cli: ok"
