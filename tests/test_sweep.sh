#!/bin/bash
# test_sweep.sh BUILD_DIR: rtbush-sweep (docs/sweeps.md).
#  1. a 4-point grid sweep on GNU parallel gives, point by point, the same JSON values (text
#     equal: same binary, same inputs, so bitwise the same doubles) as 4 rtbush-batch runs
#     written out by hand here, and its CSV carries those values; the overrides change the
#     results (a sweep that ignored them would fail here);
#  2. a failing point is reported with its parameters and the batch's error, marked in the CSV,
#     the other point still runs, the sweep exits 3;
#  3. the random designs are reproducible and the Latin hypercube is stratified;
#  4. a gather or a point run on a directory planned from an edited sweep file is refused;
#  5. bad sweep files give file:line:col errors and exit 1; bad batch options exit 2 (usage).
# The points over a real sshd: tests/test_sweep_ssh.sh; on a real Slurm: test_sweep_slurm.sh.
# Skips (77) without GNU parallel or python3.
set -u
BUILD=$(cd "${1:?usage: test_sweep.sh BUILD_DIR}" && pwd)
SRC=$(cd "$(dirname "$0")/.." && pwd)
SWEEP=$BUILD/rtbush-sweep
BATCH=$BUILD/rtbush-batch
command -v parallel >/dev/null || { echo "SKIP: GNU parallel not installed"; exit 77; }
command -v python3 >/dev/null || { echo "SKIP: python3 not installed"; exit 77; }
TMP=$(mktemp -d /tmp/rtbush_test_sweep.XXXXXX)
trap 'rm -rf "$TMP"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
now() { date +%s.%N; }
since() { python3 -c "import sys; print('%.2f' % (float(sys.argv[2]) - float(sys.argv[1])))" "$1" "$(now)"; }
SCEN=$SRC/config/scenarios/lane_change_90.yaml
T_START=$(now)

# ---- 1. four points against four direct runs ----------------------------------------------
# The lane change shortened to 1 s at 72 km/h; a clearance of 0.1 mm needs fixed stages (the
# automatic choice sees no stiffness inside the gap at the start, docs/sweeps.md).
cat >"$TMP/four.yaml" <<EOF
sweep:
  name: four
  scenario: $SCEN
  duration: 1.0
  parameters:
    bushing_stiffness_scale: [0.5, 1.5]
    damping_scale: {min: 0.5, max: 1.5, n: 2}
    clearance: 0.0001
    speed_kmh: 72
    stages: 15
  outputs: [peaks.lateral_acceleration, peaks.roll, peaks.roll_acceleration,
            bushings.rb1_l.radial, bushings.rb3_r.angular, warnings, max_drift]
EOF
t0=$(now)
"$SWEEP" "$TMP/four.yaml" --out "$TMP/four" --jobs 2 >"$TMP/four.log" 2>&1
rc=$?
t_sweep=$(since "$t0")
[ $rc = 0 ] || { cat "$TMP/four.log"; fail "the 4-point sweep exited $rc"; }
t0=$(now)
k=0
for ks in 0.5 1.5; do
    for cs in 0.5 1.5; do
        # by hand: the options the sweep must pass (72 km/h = 20 m/s)
        "$BATCH" "$SCEN" --duration 1 --bushing-stiffness-scale $ks --damping-scale $cs \
            --clearance 0.0001 --initial-speed 20 --stages 15 --summary-json "$TMP/direct$k.json" \
            >"$TMP/direct$k.log" 2>&1 || fail "direct run $k failed: $(tail -1 "$TMP/direct$k.log")"
        k=$((k + 1))
    done
done
t_direct=$(since "$t0")
# the paper's bushings, no overrides, for the "overrides change the results" check
"$BATCH" "$SCEN" --duration 1 --initial-speed 20 --stages 15 --summary-json "$TMP/plain.json" \
    >"$TMP/plain.log" 2>&1 || fail "the plain run failed"
python3 - "$TMP" <<'EOF' || exit 1
import csv, json, sys
tmp = sys.argv[1]
def load(p):  # numbers kept as their text: equal text = the same double printed the same way
    return json.load(open(p), parse_float=str, parse_int=str)
timing = ("wall_time", "real_time_factor")  # the only fields that may differ between runs
rows = list(csv.DictReader(open(tmp + "/four/results.csv")))
assert len(rows) == 4, "expected 4 rows, got %d" % len(rows)
for k in range(4):
    s = load("%s/four/points/p%05d.json" % (tmp, k))
    d = load("%s/direct%d.json" % (tmp, k))
    for f in timing:
        s.pop(f), d.pop(f)
    if s != d:
        diff = [key for key in d if s.get(key) != d[key]]
        sys.exit("FAIL: point %d differs from its direct run in %s" % (k, diff))
    r = rows[k]
    assert r["status"] == "ok" and r["error"] == "", r
    for col in ("peaks.lateral_acceleration", "peaks.roll", "peaks.roll_acceleration",
                "warnings", "max_drift", "bushings.rb1_l.radial", "bushings.rb3_r.angular"):
        v = d
        for part in col.split("."):
            v = v[part]
        assert r[col] == v, "point %d %s: CSV %s, direct run %s" % (k, col, r[col], v)
ks = [r["bushing_stiffness_scale"] for r in rows]
cs = [r["damping_scale"] for r in rows]
assert ks == ["0.5", "0.5", "1.5", "1.5"] and cs == ["0.5", "1.5", "0.5", "1.5"], (ks, cs)
ov = load(tmp + "/direct3.json")["overrides"]
assert ov["bushing_stiffness_scale"] == "1.5" and ov["damping_scale"] == "1.5", ov
assert ov["clearance"] == "0.0001", ov
# each override changes the result: stiffness (rows 0/2), damping (rows 0/1), clearance and
# the scales together (plain run / row 0 have the same speed and stages)
rb = [r["bushings.rb1_l.radial"] for r in rows]
assert rb[0] != rb[2] and rb[0] != rb[1], rb
plain = load(tmp + "/plain.json")
assert plain["bushings"]["rb1_l"]["radial"] != rb[0] and float(plain["speed"]) == 20.0
print("4 points equal to the direct runs; CSV rows", [r["peaks.lateral_acceleration"] for r in rows])
EOF
for png in peaks_lateral_acceleration peaks_roll bushings_rb1_l_radial; do
    f=$TMP/four/plots/$png.png
    [ -s "$f" ] && [ "$(head -c 4 "$f" | tail -c 3)" = PNG ] || fail "no plot $f"
done
echo "sweep of 4 points: ${t_sweep} s; the 4 direct runs one after the other: ${t_direct} s"

# ---- 2. a failing point ---------------------------------------------------------------------
cat >"$TMP/bad_point.yaml" <<EOF
sweep:
  scenario: $SCEN
  duration: 0.2
  parameters:
    variant: [bushing, nosuch]
  outputs: [peaks.lateral_acceleration]
EOF
"$SWEEP" "$TMP/bad_point.yaml" --out "$TMP/bp" --jobs 2 >"$TMP/bp.log" 2>&1
rc=$?
[ $rc = 3 ] || { cat "$TMP/bp.log"; fail "a sweep with a failing point exited $rc, not 3"; }
grep -q "point 1 failed (variant=nosuch): rtbush-batch exit 1: .*unknown variant 'nosuch'" \
    "$TMP/bp.log" || { cat "$TMP/bp.log"; fail "the failed point is not reported"; }
python3 - "$TMP/bp/results.csv" <<'EOF' || fail "the failed point is not marked in the CSV"
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
assert [r["status"] for r in rows] == ["ok", "failed"], rows
assert rows[0]["peaks.lateral_acceleration"] != "" and rows[1]["peaks.lateral_acceleration"] == ""
assert "unknown variant 'nosuch'" in rows[1]["error"], rows[1]
EOF
echo "failing point: reported, marked, exit 3 (at $(since "$T_START") s)"

# ---- 3. random designs ------------------------------------------------------------------------
cat >"$TMP/lhs.yaml" <<EOF
sweep:
  scenario: $SCEN
  design: lhs
  points: 8
  seed: 42
  parameters:
    bushing_stiffness_scale: {min: 1, max: 2}
    clearance: {min: 0, max: 0.0008}
    variant: [bushing, compliant]
EOF
"$SWEEP" "$TMP/lhs.yaml" --list >"$TMP/lhs1.txt" || fail "--list of the lhs design failed"
"$SWEEP" "$TMP/lhs.yaml" --list >"$TMP/lhs2.txt" || fail "--list of the lhs design failed"
cmp -s "$TMP/lhs1.txt" "$TMP/lhs2.txt" || fail "the same seed gave two designs"
sed 's/seed: 42/seed: 43/' "$TMP/lhs.yaml" >"$TMP/lhs43.yaml"
"$SWEEP" "$TMP/lhs43.yaml" --list >"$TMP/lhs3.txt"
cmp -s "$TMP/lhs1.txt" "$TMP/lhs3.txt" && fail "seeds 42 and 43 gave the same design"
[ "$("$SWEEP" "$TMP/lhs.yaml" --count)" = 8 ] || fail "--count is not 8"
python3 - "$TMP/lhs1.txt" <<'EOF' || fail "the Latin hypercube is not stratified"
import re, sys
pts = [dict(kv.split("=") for kv in l.split(": ", 1)[1].split())
       for l in open(sys.argv[1]) if re.match(r"^\d+: ", l)]
assert len(pts) == 8
k = sorted(int((float(p["bushing_stiffness_scale"]) - 1) * 8) for p in pts)
c = sorted(int(float(p["clearance"]) / 0.0008 * 8) for p in pts)
assert k == list(range(8)) and c == list(range(8)), (k, c)  # one point per stratum
v = [p["variant"] for p in pts]
assert v.count("bushing") == 4 and v.count("compliant") == 4, v
EOF
echo "lhs design: reproducible, stratified (at $(since "$T_START") s)"

# ---- 4. a sweep file edited after planning: the gather (and any task) refuses to mix designs.
# The points on real ssh hosts and on a real Slurm cluster: tests/test_sweep_ssh.sh and
# tests/test_sweep_slurm.sh.
sed 's/bushing_stiffness_scale: \[0.5, 1.5\]/bushing_stiffness_scale: [0.25, 1.5]/' \
    "$TMP/four.yaml" >"$TMP/four_edited.yaml"
cmp -s "$TMP/four.yaml" "$TMP/four_edited.yaml" && fail "the edit did not change the sweep file"
"$SWEEP" "$TMP/four_edited.yaml" --out "$TMP/four" --gather >"$TMP/edited.log" 2>&1
rc=$?
[ $rc = 1 ] && grep -q "was planned from another design" "$TMP/edited.log" ||
    { cat "$TMP/edited.log"; fail "a gather with an edited sweep file exited $rc"; }
"$SWEEP" "$TMP/four_edited.yaml" --out "$TMP/four" --point 0 >"$TMP/edited.log" 2>&1
rc=$?
[ $rc = 1 ] && grep -q "was planned from another design" "$TMP/edited.log" ||
    { cat "$TMP/edited.log"; fail "a point run with an edited sweep file exited $rc"; }
echo "edited sweep file: gather and point refused (at $(since "$T_START") s)"

# ---- 5. bad sweep files: file:line:col and what is wrong --------------------------------------
n=0
bad() { # bad EXPECTED_LINE:COL 'message part' <<< yaml
    n=$((n + 1))
    f=$TMP/bad$n.yaml
    cat >"$f"
    "$SWEEP" "$f" --list >"$TMP/bad.out" 2>&1
    rc=$?
    [ $rc = 1 ] || fail "bad file $n: exit $rc, not 1 ($(cat "$TMP/bad.out"))"
    grep -qF "$f:$1: $2" "$TMP/bad.out" || fail "bad file $n: expected '$f:$1: $2', got '$(cat "$TMP/bad.out")'"
}
bad 3:3 "unknown key 'scenery' in sweep" <<EOF
sweep:
  scenario: $SCEN
  scenery: x
  parameters: {damping_scale: [1]}
EOF
bad 4:5 "unknown parameter 'stiffness'" <<EOF
sweep:
  scenario: $SCEN
  parameters:
    stiffness: [1, 2]
EOF
bad 4:34 "sweep.parameters: key 'bushing_stiffness_scale', item 2: expected a positive number (got '-1')" <<EOF
sweep:
  scenario: $SCEN
  parameters:
    bushing_stiffness_scale: [1, -1]
EOF
bad 4:24 "sweep.parameters: key 'damping_scale', item 2: expected a number (got 'two')" <<EOF
sweep:
  scenario: $SCEN
  parameters:
    damping_scale: [1, two]
EOF
bad 4:34 "sweep.parameters.clearance: key 'max': max must be above min" <<EOF
sweep:
  scenario: $SCEN
  parameters:
    clearance: {min: 0.001, max: 0.0005, n: 3}
EOF
bad 4:16 "sweep.parameters.clearance: a grid range needs n" <<EOF
sweep:
  scenario: $SCEN
  parameters:
    clearance: {min: 0, max: 0.001}
EOF
bad 3:11 "sweep: design lhs needs 'points'" <<EOF
sweep:
  scenario: $SCEN
  design: lhs
  parameters: {damping_scale: {min: 1, max: 2}}
EOF
bad 4:3 "sweep: key 'points' is for the random designs" <<EOF
sweep:
  scenario: $SCEN
  design: grid
  points: 4
  parameters: {damping_scale: [1, 2]}
EOF
bad 2:13 "sweep: key 'scenario': cannot read" <<EOF
sweep:
  scenario: nowhere.yaml
  parameters: {damping_scale: [1, 2]}
EOF
bad 4:13 "sweep: key 'outputs': 'peaks.lateral_accel' is not a field" <<EOF
sweep:
  scenario: $SCEN
  parameters: {damping_scale: [1, 2]}
  outputs: [peaks.lateral_accel]
EOF
bad 4:15 "sweep.parameters: key 'variant', item 1: names are letters" <<EOF
sweep:
  scenario: $SCEN
  parameters:
    variant: [a b]
EOF
bad 5:5 "sweep.parameters: 'speed' and 'speed_kmh' set the same value" <<EOF
sweep:
  scenario: $SCEN
  parameters:
    speed_kmh: [60]
    speed: [20]
EOF
bad 4:3 "YAML syntax" <<EOF
sweep:
  scenario: $SCEN
  parameters: {damping_scale: [1, 2]
  outputs: [warnings]
EOF
bad 4:16 "sweep.parameters: key 'substeps', item 1: expected 'auto' or an integer in [1, 100000] (got '0')" <<EOF
sweep:
  scenario: $SCEN
  parameters:
    substeps: [0, 2]
EOF
echo "$n bad sweep files: file:line:col errors (at $(since "$T_START") s)"
for opt in "--clearance -1" "--damping-scale 0" "--bushing-stiffness-scale x" "--duration -2"; do
    # shellcheck disable=SC2086
    "$BATCH" "$SCEN" $opt >"$TMP/opt.out" 2>&1
    rc=$?
    [ $rc = 2 ] || fail "rtbush-batch $opt exited $rc, not 2"
    grep -q "rtbush-batch: ${opt%% *} expects" "$TMP/opt.out" || fail "rtbush-batch $opt: $(cat "$TMP/opt.out")"
done
echo "PASS"
