#!/usr/bin/env bash
# Runs every benchmark program built into BUILD/bench and prints their figures.
set -euo pipefail
build=${1:-build}
for b in "$build"/bench/bench_*; do
  [[ -x "$b" ]] || continue
  echo "== $(basename "$b")"
  "$b"
done
echo "== study app frame timing"
"$(dirname "$0")/bench-study.sh" "$build"
