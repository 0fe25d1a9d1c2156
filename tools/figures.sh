#!/usr/bin/env bash
# make figures: run the paper's six scenarios (bumps and lane change at 60/90/120 km/h) with the
# ideal, bushing and compliant variants of the paper car, then draw the paper's Figs. 17-19, 21-23
# and 25 into docs/figures/ and write a summary table of the peaks.
#   tools/figures.sh [BUILD_DIR]      (default: build)
# Outputs: BUILD_DIR/figures/{bumps,lane_change}_{60,90,120}_{ideal,bushing,compliant}.{csv,json,log},
#          BUILD_DIR/figures/summary.md, docs/figures/*.png. Exits non-zero if any run fails.
set -euo pipefail
BUILD=${1:-build}
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
BATCH="$BUILD/rtbush-batch"
OUT="$BUILD/figures"
FIG=docs/figures
EVERY=${EVERY:-2}
[ -x "$BATCH" ] || { echo "figures: $BATCH not found (build first: make build)" >&2; exit 1; }
command -v gnuplot >/dev/null || { echo "figures: gnuplot not found (apt-get install gnuplot-nox)" >&2; exit 1; }
mkdir -p "$OUT" "$FIG"

SPEEDS=(60 90 120)
VARIANTS=(ideal bushing compliant)
failed=()
for sc in bumps lane_change; do
    for v in "${SPEEDS[@]}"; do
        for var in "${VARIANTS[@]}"; do
            name=${sc}_${v}_${var}
            if "$BATCH" "config/scenarios/${sc}_${v}.yaml" --variant "$var" --every "$EVERY" \
                --csv "$OUT/$name.csv" --summary-json "$OUT/$name.json" >"$OUT/$name.log" 2>&1; then
                echo "figures: $name ok"
            else
                echo "figures: $name FAILED (rc $?, see $OUT/$name.log)" >&2
                failed+=("$name")
            fi
        done
    done
done
if [ ${#failed[@]} -ne 0 ]; then
    echo "figures: ${#failed[@]} run(s) failed: ${failed[*]}" >&2
    exit 1
fi

for gp in tools/figures/fig*.gp; do
    png="$FIG/$(basename "$gp" .gp).png"
    gnuplot -e "dir='$OUT'; out='$png'" "$gp"
    echo "figures: wrote $png"
done

# ---- summary of the peaks (JSON) and of a few windows of the time histories (CSV) ----
jnum() { # FILE KEY [BUSHING]: peaks.KEY of rtbush-batch's JSON summary, or bushings.BUSHING.KEY
    python3 -c 'import json, sys
d = json.load(open(sys.argv[1]))
print(repr(d["bushings"][sys.argv[3]][sys.argv[2]] if len(sys.argv) > 3 else d["peaks"][sys.argv[2]]))' "$@"
}
csvwin() { # FILE COLUMN T0 T1 -> "max|value| time" over T0 <= t <= T1
    awk -F, -v c="$2" -v t0="$3" -v t1="$4" '
        NR == 1 { for (i = 1; i <= NF; i++) if ($i == c) k = i; if (!k) exit 2; next }
        $1 >= t0 && $1 <= t1 { v = $k < 0 ? -$k : $k; if (v > m) { m = v; tm = $1 } }
        END { printf "%.6g %.3f\n", m, tm }' "$1"
}
csvrms() { # FILE COLUMN -> root mean square over the whole run
    awk -F, -v c="$2" 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == c) k = i; next }
        { s += $k * $k; n++ } END { printf "%.6g\n", sqrt(s / n) }' "$1"
}
csvat() { # FILE COLUMN T -> value at the last row with t <= T
    awk -F, -v c="$2" -v t="$3" 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == c) k = i; next }
        $1 <= t + 1e-9 { v = $k } END { printf "%.6g\n", v }' "$1"
}
mm() { awk -v x="$1" 'BEGIN { printf "%.2f", 1e3 * x }'; }
deg() { awk -v x="$1" 'BEGIN { printf "%.2f", x * 57.29577951308232 }'; }
f() { awk -v x="$1" -v p="${2:-3}" 'BEGIN { printf "%.*f", p, x }'; }

S="$OUT/summary.md"
{
    echo "# rtbush figures: summary (tools/figures.sh $BUILD, --every $EVERY)"
    echo
    echo "Peaks are |max| over the run from the JSON summaries; RMS and windows are from the CSVs."
    echo "Bodies/bushings '_l' are paper-left (y < 0), '_r' paper-right (y > 0)."
    echo
    echo "## Ride over bumps"
    echo
    echo "| speed | variant | z peak (mm) | roll acc peak (rad/s²) | roll acc RMS (rad/s²) | lateral disp. peak (m) | yaw rate peak (rad/s) |"
    echo "|---|---|---|---|---|---|---|"
    for v in "${SPEEDS[@]}"; do for var in "${VARIANTS[@]}"; do
        j="$OUT/bumps_${v}_${var}.json"; c="$OUT/bumps_${v}_${var}.csv"
        echo "| $v | $var | $(mm "$(jnum "$j" vertical_displacement)") | $(f "$(jnum "$j" roll_acceleration)" 2) | $(f "$(csvrms "$c" roll_acc)" 2) | $(f "$(jnum "$j" lateral_displacement)" 3) | $(f "$(jnum "$j" yaw_rate)" 3) |"
    done; done
    echo
    echo "### Bushing peaks over the bumps (bushing variant; value @ time)"
    echo
    echo "| speed | bushing | radial (mm) | tangential (mm) | angular (deg) |"
    echo "|---|---|---|---|---|"
    for v in "${SPEEDS[@]}"; do for b in rb1_l rb1_r rb2_l rb2_r rb3_l rb3_r; do
        j="$OUT/bumps_${v}_bushing.json"
        echo "| $v | $b | $(mm "$(jnum "$j" radial "$b")") @ $(f "$(jnum "$j" radial_t "$b")" 3) | $(mm "$(jnum "$j" tangential "$b")") @ $(f "$(jnum "$j" tangential_t "$b")" 3) | $(deg "$(jnum "$j" angular "$b")") @ $(f "$(jnum "$j" angular_t "$b")" 3) |"
    done; done
    echo
    echo "## Lane change"
    echo
    echo "| speed | variant | lat. disp. peak (m) | y(1.5 s) (m) | y(3.0 s) (m) | lat. acc peak (m/s²) | yaw rate peak (rad/s) | yaw rate (3.0 s) (rad/s) | roll acc peak (rad/s²) |"
    echo "|---|---|---|---|---|---|---|---|---|"
    for v in "${SPEEDS[@]}"; do for var in "${VARIANTS[@]}"; do
        j="$OUT/lane_change_${v}_${var}.json"; c="$OUT/lane_change_${v}_${var}.csv"
        echo "| $v | $var | $(f "$(jnum "$j" lateral_displacement)" 2) | $(f "$(csvat "$c" y 1.5)" 2) | $(f "$(csvat "$c" y 3.0)" 2) | $(f "$(jnum "$j" lateral_acceleration)" 2) | $(f "$(jnum "$j" yaw_rate)" 3) | $(f "$(csvat "$c" yaw_rate 3.0)" 3) | $(f "$(jnum "$j" roll_acceleration)" 2) |"
    done; done
    echo
    echo "### RB1 radial deformation in the lane change: max in the first-steer window (0.2-0.8 s) and the counter-steer window (0.8-1.4 s), value (mm) @ time (s)"
    echo
    echo "| speed | variant | rb1_r (y > 0) 0.2-0.8 s | rb1_r 0.8-1.4 s | rb1_l (y < 0) 0.2-0.8 s | rb1_l 0.8-1.4 s | rb1_l/r at t = 0 |"
    echo "|---|---|---|---|---|---|---|"
    for v in "${SPEEDS[@]}"; do for var in bushing compliant; do
        c="$OUT/lane_change_${v}_${var}.csv"
        cell() { set -- $(csvwin "$c" "$1" "$2" "$3"); echo "$(mm "$1") @ $2"; }
        echo "| $v | $var | $(cell rb1_r_radial 0.2 0.8) | $(cell rb1_r_radial 0.8 1.4) | $(cell rb1_l_radial 0.2 0.8) | $(cell rb1_l_radial 0.8 1.4) | $(mm "$(csvat "$c" rb1_l_radial 0)") |"
    done; done
} >"$S"
echo "figures: wrote $S"
