#!/bin/bash
# test_runparams.sh BUILD_DIR: rtbush-batch's run parameters and summary keys, listed once in
# server/tools/rb_runparams.h, agree between rtbush-batch, rtbush-sweep and docs/sweeps.md
# (issue 19 item 4), and the summary is valid JSON (issue 14: written through jansson):
#  1. every parameter `rtbush-sweep --parameters` prints is an option in `rtbush-batch --help`,
#     a row "| `key` | `--option` |" of docs/sweeps.md, and the option rtbush-sweep --list puts
#     on the point's command line;
#  2. rtbush-batch takes every parameter option with a valid value (one run with all of them),
#     and its summary has every key `rtbush-sweep --outputs` prints (the bushing variant has
#     every bushing);
#  3. the initial speed is --initial-speed M/S or --speed-kmh KMH; --speed (a playback factor
#     in the other tools) is refused with exit 2 naming --initial-speed; both speeds together
#     are refused;
#  4. a scenario name with a quote and a backslash gives a valid JSON summary with that name.
# Before this test's commit rtbush-sweep had no --parameters and rtbush-batch no
# --initial-speed (its --speed was the initial speed) and wrote the summary with printf.
set -u
BUILD=$(cd "${1:?usage: test_runparams.sh BUILD_DIR}" && pwd)
SRC=$(cd "$(dirname "$0")/.." && pwd)
SWEEP=$BUILD/rtbush-sweep
BATCH=$BUILD/rtbush-batch
command -v python3 >/dev/null || { echo "SKIP: python3 not installed"; exit 77; }
TMP=$(mktemp -d /tmp/rtbush_test_runparams.XXXXXX)
trap 'rm -rf "$TMP"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
SCEN=$SRC/config/scenarios/lane_change_90.yaml

# ---- 1. the names agree ----------------------------------------------------------------------
"$SWEEP" --parameters >"$TMP/params.tsv" || fail "rtbush-sweep --parameters exited $?"
"$SWEEP" --outputs >"$TMP/outputs.txt" || fail "rtbush-sweep --outputs exited $?"
"$BATCH" --help >"$TMP/help.txt" || fail "rtbush-batch --help exited $?"
np=$(wc -l <"$TMP/params.tsv")
[ "$np" -ge 10 ] || fail "only $np parameters listed"
[ "$(wc -l <"$TMP/outputs.txt")" -ge 58 ] || fail "only $(wc -l <"$TMP/outputs.txt") outputs listed"
args=()
while IFS=$'\t' read -r key opt kind max help; do
    grep -qE -- "^ +(-., )?$opt " "$TMP/help.txt" || fail "rtbush-batch --help has no $opt (sweep key $key)"
    grep -qF -- "| \`$key\` | \`$opt\` |" "$SRC/docs/sweeps.md" ||
        fail "docs/sweeps.md has no row | \`$key\` | \`$opt\` |"
    case $kind in
        number\>0) v=1; [ "$key" = speed ] && v=20; [ "$key" = speed_kmh ] && v=72 ;;
        number\>=0) v=0 ;;
        count\|auto) v=auto ;;
        name) v=bushing; [ "$key" = table ] && v=rkc2 ;;
        *) fail "unknown kind '$kind' of $key" ;;
    esac
    # the option the sweep passes for this key, with the value as written
    printf 'sweep:\n  scenario: %s\n  parameters:\n    %s: [%s]\n' "$SCEN" "$key" "$v" >"$TMP/one.yaml"
    "$SWEEP" "$TMP/one.yaml" --list >"$TMP/one.txt" || fail "--list of a sweep over $key exited $?"
    grep -qF -- " $opt $v" "$TMP/one.txt" || fail "the sweep over $key does not pass '$opt $v': $(cat "$TMP/one.txt")"
    # one run with every parameter (the first of each group: speed, not speed_kmh)
    case $key in speed_kmh) continue ;; esac
    args+=("$opt" "$v")
done <"$TMP/params.tsv"
echo "$np parameters: in rtbush-batch --help, in docs/sweeps.md, passed by the sweep"

# ---- 2. one run with every option; every summary key present ---------------------------------
"$BATCH" "$SCEN" --duration 0.05 "${args[@]}" --summary-json "$TMP/all.json" >"$TMP/all.log" 2>&1 ||
    { cat "$TMP/all.log"; fail "rtbush-batch ${args[*]} exited $?"; }
python3 - "$TMP/all.json" "$TMP/outputs.txt" <<'PY' || fail "the summary lacks keys the sweep may gather"
import json, sys
d = json.load(open(sys.argv[1]))
keys = [l.strip() for l in open(sys.argv[2]) if l.strip()]
for k in keys:
    v = d
    for part in k.split("."):
        assert isinstance(v, dict) and part in v, "summary has no %s" % k
        v = v[part]
    assert not isinstance(v, (dict, list)), "%s is not a scalar" % k
assert d["speed"] == 20.0 and d["variant"] == "bushing" and d["integrator"]["table"] == "rkc2", d
assert d["overrides"]["clearance"] == 0.0 and d["overrides"]["damping_scale"] == 1.0, d["overrides"]
print("%d summary keys present; speed %g m/s" % (len(keys), d["speed"]))
PY

# ---- 3. the initial speed's names ------------------------------------------------------------
"$BATCH" "$SCEN" --duration 0.01 --speed 20 >"$TMP/speed.out" 2>&1
rc=$?
[ $rc = 2 ] || fail "rtbush-batch --speed 20 exited $rc, not 2"
grep -q "rtbush-batch: --speed '20': .*--initial-speed M/S or --speed-kmh KMH" "$TMP/speed.out" ||
    fail "rtbush-batch --speed: $(cat "$TMP/speed.out")"
"$BATCH" "$SCEN" --duration 0.01 --initial-speed=20 --speed-kmh 72 >"$TMP/both.out" 2>&1
rc=$?
[ $rc = 2 ] && grep -q "\-\-initial-speed and --speed-kmh set the same value" "$TMP/both.out" ||
    fail "both speeds: exit $rc, $(cat "$TMP/both.out")"
"$BATCH" "$SCEN" --duration 0.01 --speed-kmh=72 --json "$TMP/kmh.json" >"$TMP/kmh.log" 2>&1 ||
    fail "--speed-kmh 72 exited $?"
python3 -c "import json,sys; s=json.load(open(sys.argv[1]))['speed']; assert abs(s-20)<1e-12, s" \
    "$TMP/kmh.json" || fail "--speed-kmh 72 is not 20 m/s"
echo "--initial-speed, --speed-kmh; --speed refused (exit 2)"

# the sweep's modes exclude each other (before: the last one given won)
printf 'sweep:\n  scenario: %s\n  parameters:\n    damping_scale: [1, 2]\n' "$SCEN" >"$TMP/two.yaml"
"$SWEEP" "$TMP/two.yaml" --list --count >"$TMP/modes.out" 2>&1
rc=$?
[ $rc = 2 ] && grep -q "exclude each other" "$TMP/modes.out" || fail "--list --count: exit $rc, $(cat "$TMP/modes.out")"
[ "$("$SWEEP" "$TMP/two.yaml" --count)" = 2 ] || fail "--count of two points"

# ---- 4. a name JSON must escape --------------------------------------------------------------
sed "s#name: .*#name: 'lane\"change\"back\\\\slash'#; s#\.\./#$SRC/config/#g" "$SCEN" >"$TMP/quoted.yaml"
"$BATCH" "$TMP/quoted.yaml" --duration 0.01 --summary-json "$TMP/quoted.json" >"$TMP/quoted.log" 2>&1 ||
    { cat "$TMP/quoted.log"; fail "the quoted scenario exited $?"; }
python3 - "$TMP/quoted.json" <<'PY' || fail "the summary of a quoted name is not valid JSON: $(head -3 "$TMP/quoted.json")"
import json, sys
d = json.load(open(sys.argv[1]))
assert d["scenario"] == 'lane"change"back\\slash', d["scenario"]
print("scenario name %r: valid JSON" % d["scenario"])
PY
echo "PASS"
