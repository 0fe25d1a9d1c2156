#!/bin/bash
# test_yaml_errors.sh BUILD_DIR SOURCE_DIR: the same four mistakes (a quoted number, a negative
# number where a positive one is required, an unknown key, a duplicate key) fed to every YAML
# loader of rtbush (model, scenario, server configuration, sweep, controls, track), and each
# message checked for the one shape of server/yaml (rb_yaml.h):
#   FILE:LINE:COL: [<element>: ]key 'K': expected ... (got '...')
#   FILE:LINE:COL: unknown key 'Kx' ...
#   FILE:LINE:COL: [<element>: ]duplicate key '[section.]K' (first at line L, col C)
# with LINE:COL the position of the value (number mistakes) or of the key (key mistakes).
# No program gets as far as a bus (they stop at the file); should one load it, it is on memq://.
# Before issue 19 the controls said "gain: 'abc' is not a number", the track "not a number for
# 'x' (got y)" without a column, the sweep "expected a number > 0", the server configuration
# 'expected a number (got "x")'; a quoted number loaded in all four, a duplicate key in three.
set -u
B=$(cd "${1:?build dir}" && pwd)
S=$(cd "${2:?source dir}" && pwd)
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
fail() {
    echo "FAIL: $*" >&2
    exit 1
}
n=0

# LINE:COL of the last line holding TEXT (or the first with "first"), plus OFF columns
at() {
    awk -v t="$2" -v w="${3:-last}" -v off="${4:-0}" \
        '{ i = index($0, t); if (i) { l = NR; c = i + off; if (w == "first") exit } }
         END { print l ":" c }' "$1"
}

# loader NAME TEMPLATE LINE INDENT KEY CMD... : TEMPLATE holds LINE ("<INDENT>KEY: <value>")
# once or more; the first one is replaced by each mistake in turn; CMD runs with @F@ the file.
loader() {
    local name=$1 tmpl=$2 line=$3 ind=$4 key=$5
    shift 5
    local kinds="quoted negative unknown duplicate" kind
    local sec="([a-z_]+\\.)?" # the server configuration names its keys section.key
    for kind in $kinds; do
        local f=$TMP/$name.$kind.yaml repl
        case $kind in
        quoted) repl="$ind$key: \"2\"" ;;
        negative) repl="$ind$key: -1" ;;
        unknown) repl="$line"$'\n'"$ind${key}x: 2" ;;
        duplicate) repl="$line"$'\n'"$line" ;;
        esac
        L="$line" R="$repl" awk 'BEGIN { l = ENVIRON["L"]; r = ENVIRON["R"] }
            !done && $0 == l { print r; done = 1; next } { print }
            END { if (!done) exit 3 }' "$tmpl" >"$f" || fail "$name: line '$line' not in $tmpl"
        local cmd=() a
        for a in "$@"; do cmd+=("${a//@F@/$f}"); done
        local rc=0
        timeout 60 "${cmd[@]}" >"$TMP/out" 2>&1 </dev/null || rc=$?
        [ $rc -ne 0 ] || fail "$name/$kind: exit 0 ($(cat "$TMP/out"))"
        local pos want
        case $kind in
        quoted)
            pos=$(at "$f" "$key: \"2\"" last $((${#key} + 2)))
            want="key '$sec$key': expected a number \\(got the quoted string '2'\\)" ;;
        negative)
            pos=$(at "$f" "$key: -1" last $((${#key} + 2)))
            want="key '$sec$key': expected .*\\(got '-1'\\)" ;;
        unknown)
            pos=$(at "$f" "${key}x: 2")
            want="unknown key '${key}x'" ;;
        duplicate)
            local first
            first=$(at "$f" "$line" first)
            pos="$((${first%:*} + 1)):${first#*:}" # the copy right below the first
            want="duplicate key '$sec$key' \\(first at line ${first%:*}, col $((${first#*:} + ${#ind}))\\)" ;;
        esac
        [ "$kind" = duplicate ] && pos="${pos%:*}:$((${pos#*:} + ${#ind}))"
        grep -qF -- "$f:$pos: " "$TMP/out" ||
            fail "$name/$kind: no '$f:$pos: ' in '$(cat "$TMP/out")'"
        local msg
        msg=$(grep -F -- "$f:$pos: " "$TMP/out" | head -1)
        echo "$msg" | grep -Eq -- "$want" || fail "$name/$kind: no /$want/ in '$msg'"
        n=$((n + 1))
        echo "ok: $name/$kind: ${msg#"$TMP/"}"
    done
}

# model: a body's mass (positive)
loader model "$S/config/models/pendulum.yaml" "    mass: 1.0" "    " mass \
    "$B/rtbush-run" --duration 0.01 @F@
# scenario: its duration (positive); the paths made absolute
sed -e "s|\.\./|$S/config/|" "$S/config/scenarios/lane_change_60.yaml" >"$TMP/scenario.yaml"
loader scenario "$TMP/scenario.yaml" "  duration: 3.0" "  " duration \
    "$B/rtbush-batch" @F@
# server configuration: server.lockstep_wait_s (in [1e-6, 3600])
printf 'server:\n  mode: lockstep\n  lockstep_wait_s: 0.1\n' >"$TMP/server.yaml"
loader server "$TMP/server.yaml" "  lockstep_wait_s: 0.1" "  " lockstep_wait_s \
    "$B/server/app/rtbush-server" --config @F@ --set lcm.url=memq://
# sweep: sweep.duration (positive)
printf 'sweep:\n  scenario: %s\n  duration: 1\n  parameters: {damping_scale: [1, 2]}\n' \
    "$S/config/scenarios/lane_change_60.yaml" >"$TMP/sweep.yaml"
loader sweep "$TMP/sweep.yaml" "  duration: 1" "  " duration "$B/rtbush-sweep" @F@ --list
# controls: steering.gain (in [0.01, 100])
loader controls "$S/config/controls.yaml" "  gain: 1.0" "  " gain \
    "$B/clients/drive/rtbush-drive" --controls @F@ --lcm-url memq:// --no-window --wall-time 0.1
# track: track.cone_spacing (positive)
loader track "$S/config/tracks/iso3888_1.yaml" "  cone_spacing: 5.0" "  " cone_spacing \
    "$B/clients/driver/rtbush-driver" --track @F@ --lcm-url memq:// --timeout-s 1
echo "ok: $n mistakes, 6 loaders, one message shape"
