#!/bin/bash
# test_road_cli.sh RTBUSH_ROAD: rtbush-road (docs/roads.md) from the command line: --st prints
# the world point as JSON (checked against the road's geometry), --xy gives (road, s, t) back,
# --crg adds the surface, a point on no road and a malformed file exit 1 naming file:line, a
# usage error exits 2, --plot draws a PNG.
set -u
EXE=${1:?usage: test_road_cli.sh RTBUSH_ROAD}
cd "$(dirname "$0")/.."
fail=0
bad() { echo "FAIL: $*"; fail=1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# the arc of junction_t.xodr (road 11: centre (50, 20), radius 20) at s = 10 pi (its end)
out=$("$EXE" config/roads/junction_t.xodr --st 11 31.41592653589793 -1.5) || bad "--st exit $?"
echo "$out" | python3 -c '
import json, math, sys
p = json.load(sys.stdin)
assert p["road"] == "11" and p["lane"] == -1 and p["lane_type"] == "driving", p
assert abs(p["x"] - 71.5) < 1e-9 and abs(p["y"] - 20.0) < 1e-9, p   # radius 21.5, heading north
assert abs(p["heading"] - math.pi / 2) < 1e-10 and abs(p["normal"][2] - 1) < 1e-12, p
' || bad "--st: wrong point: $out"
# the inverse of a point of the country road, negative values as arguments
out=$("$EXE" config/roads/country_road.xodr --st 2 123.4 -2.25) || bad "--st exit $?"
x=$(echo "$out" | python3 -c 'import json,sys; p=json.load(sys.stdin); print(repr(p["x"]), repr(p["y"]))')
out=$("$EXE" config/roads/country_road.xodr --xy $x) || bad "--xy exit $?"
echo "$out" | python3 -c '
import json, sys
p = json.load(sys.stdin)
assert p["road"] == "2" and abs(p["s"] - 123.4) < 1e-6 and abs(p["t"] + 2.25) < 1e-6, p
assert p["lane"] == -1, p
' || bad "--xy: not the point back: $out"
# --crg: the cobbles' pothole at u = 6, v = -0.7 is 40 mm deep (minus the 5 mm joint level)
out=$("$EXE" config/roads/paper_bumps.xodr --crg config/roads/cobbles.crg --st bumps 6 -0.7) ||
    bad "--crg exit $?"
echo "$out" | python3 -c '
import json, sys
p = json.load(sys.stdin)
assert abs(p["z"] - (-0.045)) < 2e-3, p
' || bad "--crg: wrong height: $out"
# a point on no road: exit 1 and a message
out=$("$EXE" config/roads/junction_t.xodr --xy 500 500 2>&1); rc=$?
[ $rc -eq 1 ] || bad "--xy off the road: exit $rc"
echo "$out" | grep -q "on no road" || bad "--xy off the road: '$out'"
# a malformed file: exit 1, file:line
printf '<OpenDRIVE>\n<header revMajor="1" revMinor="6"/>\n<road id="1">\n</road>\n</OpenDRIVE>\n' >"$tmp/bad.xodr"
out=$("$EXE" "$tmp/bad.xodr" --st 1 0 0 2>&1); rc=$?
[ $rc -eq 1 ] || bad "malformed: exit $rc"
echo "$out" | grep -q "bad.xodr:3:0: <road> has no attribute 'length'" || bad "malformed: '$out'"
# --write-crg: the cobbles in the binary formats give the same surface (KDBI exactly, KRBI to
# single precision) at the pothole; a bad format is a usage error, an unreadable input exit 1
for f in KDBI KRBI LDFI; do
  "$EXE" --crg config/roads/cobbles.crg --write-crg "$tmp/c.crg" --crg-format $f || bad "--write-crg $f: exit $?"
  out=$("$EXE" config/roads/paper_bumps.xodr --crg "$tmp/c.crg" --st bumps 6.01 -0.7) || bad "--crg $f exit $?"
  ref=$("$EXE" config/roads/paper_bumps.xodr --crg config/roads/cobbles.crg --st bumps 6.01 -0.7)
  python3 -c '
import json, sys
a, b = json.loads(sys.argv[1]), json.loads(sys.argv[2])
tol = 1e-7 if sys.argv[3] == "KRBI" else 0
assert abs(a["z"] - b["z"]) <= tol and abs(a["z"] + 0.045) < 2e-3, (a["z"], b["z"])
' "$out" "$ref" $f || bad "--write-crg $f: not the same surface"
done
"$EXE" --crg config/roads/cobbles.crg --write-crg "$tmp/c.crg" --crg-format XX >/dev/null 2>&1
[ $? -eq 2 ] || bad "--crg-format XX: not a usage error"
out=$("$EXE" --crg "$tmp/none.crg" --write-crg "$tmp/c.crg" 2>&1); rc=$?
[ $rc -eq 1 ] && echo "$out" | grep -q "none.crg" || bad "--write-crg of a missing file: exit $rc '$out'"
# --friction-map: the map's 0.4 at (road 1, s 50, lane -1) of the country road, the lane's 1.0
# without it
printf '$ROAD_CRG\nREFERENCE_LINE_START_U = 0\nREFERENCE_LINE_END_U = 80\nREFERENCE_LINE_INCREMENT = 80\nREFERENCE_LINE_START_X = 20\n$\n$KD_DEFINITION\n#:LDFI\nD:long section at v = -5,m\nD:long section at v = 5,m\n$\n$$$$\n%20s%20s\n%20s%20s\n' 0.4 0.4 0.4 0.4 >"$tmp/mu.crg"
out=$("$EXE" config/roads/country_road.xodr --friction-map "$tmp/mu.crg" --st 1 50 -1.75) || bad "--friction-map exit $?"
echo "$out" | python3 -c 'import json,sys; p=json.load(sys.stdin); assert p["friction"] == 0.4, p' ||
    bad "--friction-map: $out"
# usage: two actions, a missing value, a bad number
"$EXE" config/roads/junction_t.xodr --st 10 1 0 --xy 1 2 >/dev/null 2>&1; rc=$?
[ $rc -eq 2 ] || bad "--st with --xy: exit $rc"
"$EXE" config/roads/junction_t.xodr --st 10 1 >/dev/null 2>&1; rc=$?
[ $rc -eq 2 ] || bad "--st with two values: exit $rc"
"$EXE" config/roads/junction_t.xodr --st 10 one 0 >/dev/null 2>&1; rc=$?
[ $rc -eq 2 ] || bad "--st with a word: exit $rc"
"$EXE" config/roads/junction_t.xodr --st 99 1 0 >/dev/null 2>&1; rc=$?
[ $rc -eq 1 ] || bad "--st on a road the file lacks: exit $rc"
# the plot
if command -v gnuplot >/dev/null; then
    "$EXE" config/roads/junction_t.xodr --plot "$tmp/j.png" || bad "--plot exit $?"
    head -c 8 "$tmp/j.png" | od -An -c | grep -q "P   N   G" || bad "--plot: not a PNG"
fi
[ $fail -eq 0 ] && echo "test_road_cli: rtbush-road answers as documented"
exit $fail
