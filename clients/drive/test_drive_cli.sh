#!/bin/sh
# test_drive_cli.sh DRIVE CONTROLS_YAML: rtbush-drive without a server or a network:
# --help, option errors (exit 2), controls file errors with file:line:col (exit 2), --calibrate
# printing the virtual joystick's raw axes, and a headless (SDL_VIDEODRIVER=dummy) window over
# memq:// saved with --screenshot: not blank, the car drawn (check_bmp.py; needs python3).
set -eu
DRIVE=$1 CONTROLS=$2
HERE=$(cd "$(dirname "$0")" && pwd)
TMP=$(mktemp -d /tmp/rtbush_drive_cli.XXXXXX)
trap 'rm -rf "$TMP"' EXIT
export SDL_VIDEODRIVER=dummy SDL_AUDIODRIVER=dummy
fail() { echo "FAIL: $*"; exit 1; }
status() { rc=0; "$@" >"$TMP/out" 2>"$TMP/err" || rc=$?; echo "$rc"; }

[ "$(status "$DRIVE" --help)" -eq 0 ] || fail "--help"
grep -q -- "--virtual-steer" "$TMP/out" || fail "--help lacks --virtual-steer"
grep -q -- "--ffb-gain" "$TMP/out" || fail "--help lacks --ffb-gain"
for bad in "--bogus" "--rate" "--rate 0" "--rate abc" "--wall-time -1" "--virtual-steer 2" \
           "--no-window --screenshot x.bmp" "--ffb-gain" "--ffb-gain abc" "--ffb-gain 2000" \
           "--ffb-max 0" "--ffb-max -5" "--keys" "--keys space@0-1" "--keys left@1-0.5" \
           "--keys left@0.1" "--keys left@0-1,," "--no-window --keys left@0-1"; do
    # shellcheck disable=SC2086
    [ "$(status "$DRIVE" $bad)" -eq 2 ] || fail "'$bad' not exit 2"
done
echo "ok: --help and option errors"

# the one command-line vocabulary (rb_opt): --version, --opt=value, a value's error names the
# option and the value
[ "$(status "$DRIVE" --version)" -eq 0 ] || fail "--version"
grep -Eq "^rtbush-drive [0-9][^ ]* \(git [^)]+\)$" "$TMP/out" || { cat "$TMP/out"; fail "--version text"; }
[ "$(status "$DRIVE" --rate=abc)" -eq 2 ] || fail "--rate=abc not exit 2"
grep -q -- "--rate expects a number from 1 to 5000 (got 'abc')" "$TMP/err" || { cat "$TMP/err"; fail "--rate=abc message"; }
[ "$(status "$DRIVE" --no-such-option)" -eq 2 ] || fail "--no-such-option not exit 2"
grep -q -- "'--no-such-option'" "$TMP/err" || { cat "$TMP/err"; fail "--no-such-option message"; }
# --duration is simulated seconds in every rtbush tool; rtbush-drive's limit is wall time
# (--wall-time): the old wall-clock --duration is refused with a message naming --wall-time
# (before, it ran for that many wall seconds)
[ "$(status "$DRIVE" --lcm-url memq:// --no-window --duration 0.2)" -eq 2 ] || fail "--duration not refused"
grep -q -- "--duration '0.2': rtbush-drive runs on the wall clock: its time limit is --wall-time S" \
    "$TMP/err" || { cat "$TMP/err"; fail "--duration message"; }
grep -q "DRIVER_INPUT sent" "$TMP/err" && fail "--duration: it ran"
echo "ok: --version, --opt=value, --duration refused for --wall-time"

printf 'steering:\n  axis: 0\n  gain: abc\n' >"$TMP/bad1.yaml"
[ "$(status "$DRIVE" --controls "$TMP/bad1.yaml")" -eq 2 ] || fail "bad1 exit"
grep -q "bad1.yaml:3:9: steering: key 'gain': expected a number (got 'abc')" "$TMP/err" || { cat "$TMP/err"; fail bad1; }
printf 'steering:\n  axis: 0\nbrake:\n  dead_zone: 0.95\n' >"$TMP/bad2.yaml"
[ "$(status "$DRIVE" --controls "$TMP/bad2.yaml")" -eq 2 ] || fail "bad2 exit"
grep -q "bad2.yaml:4:14: brake: key 'dead_zone': expected a number in \\[0, 0.9\\] (got '0.95')" "$TMP/err" || { cat "$TMP/err"; fail bad2; }
printf 'steering:\n  axis: [0\n' >"$TMP/bad3.yaml"
[ "$(status "$DRIVE" --controls "$TMP/bad3.yaml")" -eq 2 ] || fail "bad3 exit"
grep -Eq "bad3.yaml:[0-9]+:[0-9]+: " "$TMP/err" || { cat "$TMP/err"; fail bad3; }
printf 'steering:\n  axes: 0\n' >"$TMP/bad4.yaml"
[ "$(status "$DRIVE" --controls "$TMP/bad4.yaml")" -eq 2 ] || fail "bad4 exit"
grep -q "bad4.yaml:2:3: unknown key 'axes' in steering (expected one of: axis, invert," "$TMP/err" || { cat "$TMP/err"; fail bad4; }
[ "$(status "$DRIVE" --controls "$TMP/none.yaml")" -eq 2 ] || fail "missing file"
echo "ok: controls file errors with file:line:col"

[ "$(status "$DRIVE" --controls "$CONTROLS" --calibrate --virtual-steer -0.5 --wall-time 0.3)" \
    -eq 0 ] || { cat "$TMP/err"; fail "--calibrate"; }
cat "$TMP/out" | head -3
grep -q "Virtual" "$TMP/out" || fail "--calibrate: no virtual joystick listed"
grep -q "^js0 a0=-16384 .*a4=-32768 a5=-32768" "$TMP/out" || fail "--calibrate: raw axes"
echo "ok: --calibrate prints the raw axes"

[ "$(status "$DRIVE" --lcm-url memq:// --controls "$CONTROLS" --virtual-steer -0.3 \
      --wall-time=0.5 --screenshot "$TMP/shot.bmp")" -eq 0 ] || { cat "$TMP/err"; fail screenshot; }
# the virtual joystick has no haptic device: one line says force feedback is off, and why
grep -q "force feedback: off (joystick has no haptic device)\|force feedback: off (SDL haptic" \
    "$TMP/err" || { cat "$TMP/err"; fail "no force feedback line"; }
if command -v python3 >/dev/null; then
    # no server on memq://: no VEHICLE_STATE, so the status light must not be green (it was)
    python3 "$HERE/check_bmp.py" "$TMP/shot.bmp" 100 --light grey || fail "screenshot check"
    echo "ok: headless screenshot over memq://, the status light grey without vehicle state"
else
    [ -s "$TMP/shot.bmp" ] || fail "no screenshot"
    echo "python3 not found: screenshot saved, not inspected"
fi

[ "$(status "$DRIVE" --lcm-url memq:// --no-window --no-ffb --ffb-gain -2 --ffb-max 10 \
      --virtual-steer 0 --wall-time 0.2)" -eq 0 ] || { cat "$TMP/err"; fail "--no-ffb"; }
grep -q "force feedback: off (--no-ffb)" "$TMP/err" || { cat "$TMP/err"; fail "--no-ffb line"; }
echo "ok: force feedback options and status line"
