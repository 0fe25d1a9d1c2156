#!/usr/bin/env bash
# Bushing curves of docs/bushings.md: rtbush-bushing for the default bush (paper-data M10:
# a = 10 mm, b = 25 mm, L = 45 mm) and each rubber law, drawn by tools/bushing_curves.gp.
#   tools/bushing_figures.sh [BUILD_DIR]      (default: build)
# Outputs: BUILD_DIR/bushing/<law>_{finite,long}.csv and docs/figures/bushing_{polynomial,ogden,
# neo_hookean,paper,secant}.png.
set -euo pipefail
BUILD=${1:-build}
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
EXE="$BUILD/rtbush-bushing"
OUT="$BUILD/bushing"
[ -x "$EXE" ] || { echo "bushing_figures: $EXE not found (build first)" >&2; exit 1; }
command -v gnuplot >/dev/null || { echo "bushing_figures: gnuplot not found (apt-get install gnuplot-nox)" >&2; exit 1; }
mkdir -p "$OUT" docs/figures
# Plot ranges: nominal shear strains of 0.5 (radial), ~1.6 at the inner sleeve (axial),
# 2.4 at the inner sleeve (torsional) and 0.75 (conical), where the laws start to differ.
MAX="radial=0.0075,axial=0.015,torsional=1.0,conical=0.5"
for law in polynomial ogden neo-hookean paper; do
    for closed in finite long; do
        "$EXE" --law "$law" --closed "$closed" --format csv --points 101 --max-deflection "$MAX" \
            --out "$OUT/${law}_${closed}.csv"
    done
done
for law in polynomial ogden neo-hookean paper; do
    png="docs/figures/bushing_${law//-/_}.png"
    gnuplot -e "dir='$OUT'; law='$law'; out='$png'" tools/bushing_curves.gp
    echo "bushing_figures: wrote $png"
done
gnuplot -e "dir='$OUT'; law='secant'; out='docs/figures/bushing_secant.png'" tools/bushing_curves.gp
echo "bushing_figures: wrote docs/figures/bushing_secant.png"
