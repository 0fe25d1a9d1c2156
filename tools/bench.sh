#!/usr/bin/env bash
# make bench: the project's measuring instrument (issue 6, docs/performance.md). Prints figures;
# it is not a test (nothing here passes or fails on a number).
#
#   tools/bench.sh [BUILD] [--quick] [--no-doc]     (make bench, make bench BENCH_QUICK=1)
#
# Runs, from BUILD:
#   bench_suite   right-hand side by stage, 1 kHz tick against a plain loop of the same table,
#                 highest sustainable rate, scaling (chains, N cars)
#   bench_wake    wake latency of the server/rt tick loop at 1, 2, 4 kHz, with neighbours
#   bench_road    the road library's inverse query (world x, y -> road, s, t, surface) per tire
#   bench_server  the server's own tick (asfast over memq://) and the input-to-state latency
#                 over LCM udpm (?ttl=0) inside tools/netns.sh
#   bench_accuracy.py  each variant's lane change at 1 ms against the reference integrator
#                 (rtbush-batch, 10 s; quick 3 s), then the work-precision comparison: rkc2 and
#                 classical tables at several substeps, error against cost (issue 18); and
#                 MuJoCo's Euler and RK4 on the MJCF of the car when BUILD/bench_mujoco exists
#                 (built only with libmujoco-dev; else skipped with the reason)
#   bench_integrator  (full mode) the integrator tables on the stiff arm bushing, text only
# then bench/bench_report.py merges everything with the machine (CPU model, load average before
# and after, date, git commit) into bench/results.json, prints the summary, draws
# the plots (gnuplot) and, in full mode, refreshes the generated table of docs/performance.md
# and its plots docs/figures/perf_*.png (--no-doc, or --quick: the document and its plots are
# left alone, the plots go to BUILD/bench-out/figures). BENCH_QUICK=1 is --quick: the whole
# suite in about a minute and a half; full mode takes about 6-8 minutes.
set -euo pipefail
BUILD=build
QUICK=${BENCH_QUICK:-0}
[ "$QUICK" = 0 ] || QUICK=1
DOC=1
for a in "$@"; do
    case "$a" in
    --quick) QUICK=1 ;;
    --no-doc) DOC=0 ;;
    -*) echo "usage: tools/bench.sh [BUILD] [--quick] [--no-doc]" >&2; exit 2 ;;
    *) BUILD=$a ;;
    esac
done
ROOT=$(pwd)
OUT=$BUILD/bench-out
mkdir -p "$OUT"
rm -f "$OUT"/*.json "$OUT"/*.txt
q=()
[ "$QUICK" = 1 ] && q=(--quick)
for b in bench_suite bench_wake bench_server; do
    [ -x "$BUILD/$b" ] || { echo "bench.sh: $BUILD/$b is missing (build first: make build)" >&2; exit 1; }
done

cat /proc/loadavg >"$OUT/loadavg_start.txt"
t0=$(date +%s)
echo "== make bench ($([ "$QUICK" = 1 ] && echo quick || echo full) mode), $(date -u +%FT%TZ)," \
     "load average $(cut -d' ' -f1-3 /proc/loadavg), $(nproc) CPUs"

"$BUILD/bench_suite" "$ROOT" "${q[@]}" --json "$OUT/suite.json" | tee "$OUT/suite.txt"
echo
"$BUILD/bench_wake" "${q[@]}" --json "$OUT/wake.json" | tee "$OUT/wake.txt"
echo
"$BUILD/bench_tire" "$ROOT" "${q[@]}" | tee "$OUT/tire.txt"
echo
# the road library's inverse as the tires use it (docs/roads.md); figures printed, road.json
if [ -x "$BUILD/bench_road" ]; then
    "$BUILD/bench_road" "$ROOT" "${q[@]}" --json "$OUT/road.json" | tee "$OUT/road.txt"
    echo
fi
echo "== bench_server: the server's tick and input-to-state latency over LCM (namespace)"
"$BUILD/bench_server" "$ROOT" --skip-wake "${q[@]}" --json "$OUT/server.json" | tee "$OUT/server.txt"
echo
echo "== bench_accuracy: the lane change at 1 ms against the reference integrator, work-precision"
python3 bench/bench_accuracy.py "$BUILD" "$OUT/accuracy.json" "${q[@]}" | tee "$OUT/accuracy.txt"
if [ "$QUICK" = 0 ] && [ -x "$BUILD/bench_integrator" ]; then
    echo
    echo "== bench_integrator: tables on the stiff arm bushing (tech-reference f)"
    "$BUILD/bench_integrator" 5000 | tee "$OUT/integrator.txt"
fi
cat /proc/loadavg >"$OUT/loadavg_end.txt"

# the document's table and plots come from one full run; other runs draw into $OUT/figures
args=(--out "$OUT" --results bench/results.json --wall $(($(date +%s) - t0)))
[ "$QUICK" = 1 ] && args+=(--quick)
if [ "$QUICK" = 0 ] && [ "$DOC" = 1 ]; then
    args+=(--figures docs/figures --doc docs/performance.md)
else
    args+=(--figures "$OUT/figures")
fi
echo
python3 bench/bench_report.py "${args[@]}"
