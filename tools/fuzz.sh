#!/usr/bin/env bash
# make fuzz: builds the libFuzzer targets of fuzz/ with clang (ASan + UBSan, coverage) in their
# own tree and runs each for a bounded time, then prints executions, speed, coverage and
# findings per target. Exit status 1 when any target found a crash, a leak, undefined
# behaviour, a timeout or a broken invariant (its input is kept under BUILD/fuzz-run/T/).
#
#   tools/fuzz.sh [BUILD [JOBS]]            FUZZ_SECONDS per target (default 60),
#                                           FUZZ_TARGETS (default: all of fuzz/CMakeLists.txt)
#   tools/fuzz.sh merge [BUILD]             minimise: fuzz/corpus/T = -merge=1 of fuzz/corpus/T
#                                           and what the last runs found (BUILD/fuzz-run/T/new)
#
# New inputs go to BUILD/fuzz-run/T/new, never into the committed corpus; crashers to
# BUILD/fuzz-run/T/found (move them to fuzz/regress/T/ with the fix, see fuzz/README.md).
set -euo pipefail
cd "$(dirname "$0")/.."
MODE=run
if [ "${1:-}" = merge ]; then MODE=merge; shift; fi
BUILD=${1:-build-fuzz}
JOBS=${2:-2}
SECS=${FUZZ_SECONDS:-60}
command -v clang >/dev/null || { echo "fuzz.sh: clang not found (make deps installs it)" >&2; exit 1; }

CC=clang cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DRB_FUZZ=ON >/dev/null
# every target this tree configured (fuzz/CMakeLists.txt writes the list: web_msg is there only
# when libwebsockets is)
ALL=$(cat "$BUILD/fuzz/targets.txt" 2>/dev/null || true)
TARGETS=${FUZZ_TARGETS:-$ALL}
[ -n "$TARGETS" ] || { echo "fuzz.sh: no targets ($BUILD/fuzz/targets.txt, from fuzz/CMakeLists.txt)" >&2; exit 1; }
cmake --build "$BUILD" -j "$JOBS" --target $(for t in $TARGETS; do printf 'fuzz_%s ' "$t"; done)

export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export LSAN_OPTIONS=suppressions=$PWD/tests/lsan.supp
RUN=$BUILD/fuzz-run

if [ "$MODE" = merge ]; then
  for t in $TARGETS; do
    out=$RUN/$t/merged
    rm -rf "$out" && mkdir -p "$out" "$RUN/$t/new"
    "$BUILD/fuzz/fuzz_$t" -merge=1 "$out" "fuzz/corpus/$t" "$RUN/$t/new" >"$RUN/$t/merge.log" 2>&1 ||
      { echo "fuzz.sh: merge of $t failed, see $RUN/$t/merge.log" >&2; exit 1; }
    rm -rf "fuzz/corpus/$t" && cp -r "$out" "fuzz/corpus/$t"
    echo "$t: $(ls "fuzz/corpus/$t" | wc -l) inputs, $(du -sk "fuzz/corpus/$t" | cut -f1) KiB"
  done
  exit 0
fi

# JOBS targets at a time (each libFuzzer run is one process on one core); the table is printed
# in the targets' order once all have run
run_one() {
  local t=$1 dir=$RUN/$1 rc=0
  rm -f "$dir/rc"
  rm -rf "$dir/found" # this run's findings only (fixed ones live in fuzz/regress/)
  mkdir -p "$dir/new" "$dir/found"
  local dirs=("$dir/new" "fuzz/corpus/$t")
  [ -d "fuzz/regress/$t" ] && dirs+=("fuzz/regress/$t")
  # -timeout: one input running 10 s is a finding (a hang); the memory limit catches runaway
  # allocation; -print_final_stats gives the figures below
  "$BUILD/fuzz/fuzz_$t" -max_total_time="$SECS" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$dir/found/" "${dirs[@]}" >"$dir/log" 2>&1 || rc=$?
  echo "$rc" >"$dir/rc"
}
running=0
for t in $TARGETS; do
  if [ "$running" -ge "$JOBS" ]; then
    wait -n || true
    running=$((running - 1))
  fi
  run_one "$t" &
  running=$((running + 1))
done
wait

printf '%-14s %10s %8s %6s %7s %5s  %s\n' target runs exec/s cov features new findings
bad=0
for t in $TARGETS; do
  dir=$RUN/$t
  rc=$(cat "$dir/rc" 2>/dev/null || echo 1)
  stat() { sed -n "s/^stat::$1: *//p" "$dir/log" | tail -1; }
  last=$(grep -E '#[0-9]+.*cov: ' "$dir/log" | tail -1 || true)
  cov=$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<<"$last")
  ft=$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<<"$last")
  found=$(ls "$dir/found" | wc -l)
  what=none
  if [ "$rc" -ne 0 ] || [ "$found" -gt 0 ]; then
    bad=1
    what="$found input(s) in $dir/found: $(grep -m1 -E 'ERROR|runtime error|invariant broken' "$dir/log" || echo "exit $rc")"
  fi
  printf '%-14s %10s %8s %6s %7s %5s  %s\n' "$t" "$(stat number_of_executed_units)" \
    "$(stat average_exec_per_sec)" "${cov:-?}" "${ft:-?}" "$(stat new_units_added)" "$what"
done
[ "$bad" -eq 0 ] || { echo "fuzz.sh: findings above (logs: $RUN/<target>/log)" >&2; exit 1; }
