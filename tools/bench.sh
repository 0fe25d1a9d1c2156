#!/usr/bin/env bash
# make bench: engine benchmarks; prints figures (not a test).
set -euo pipefail
BUILD=${1:-build}
for b in "$BUILD"/bench_*; do
    [ -x "$b" ] || continue
    echo "== $(basename "$b")"
    "$b" "$(pwd)"
done
