#!/usr/bin/env bash
# Runs every benchmark program built into BUILD/bench and prints their figures.
set -euo pipefail
build=${1:-build}

# Start-up (app/dispatch.hpp): natlab's own commands and every --help start without libtorch,
# SDL or FFmpeg (goals: stats ≤ 50 ms, --help ≤ 30 ms); `run` and `render` start natlab-study
# and the model commands natlab-model (libtorch).
echo "== start-up"
startup=("$build/natlab stats ptukey 3 4 10" "$build/natlab --help" "$build/natlab run --help" "$build/natlab render --help"
         "$build/natlab train --help")
if command -v hyperfine >/dev/null; then
  hyperfine -N --style basic --warmup 3 --runs 20 "${startup[@]}" 2>&1 | grep -E '^Benchmark|Time|Range'
else  # hyperfine is in Debian (apt-get install hyperfine); else bash's clock, 20 runs each
  for cmd in "${startup[@]}"; do
    times=()
    for _ in $(seq 20); do
      t0=$EPOCHREALTIME
      $cmd >/dev/null 2>&1
      t1=$EPOCHREALTIME
      times+=("$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.2f", (b - a) * 1000 }')")
    done
    printf '%-40s median %6.1f ms\n' "$cmd" "$(printf '%s\n' "${times[@]}" | sort -g | sed -n 10p)"
  done
fi

# analyze with many levels (100 levels took 21 s, 1,000 ran past 120 s): Likert means
# repeat, so Tukey's p-values are computed once per distinct q.
echo "== analyze, many levels (3 ratings each)"
tmp=$(mktemp -d)
for levels in 100 1000; do
  awk -v L="$levels" 'BEGIN { srand(1); print "participant\tstimulus\tcategory\trating";
    for (l = 0; l < L; l++) for (p = 0; p < 3; p++) printf "p%d\ts%d\tL%04d\t%d\n", p, l, l, 1 + int(rand() * 5) }' \
    > "$tmp/levels$levels.tsv"
  t0=$EPOCHREALTIME
  "$build/natlab" analyze "$tmp/levels$levels.tsv" --out "$tmp/out$levels" >/dev/null
  t1=$EPOCHREALTIME
  printf '%5d levels: %6.2f s\n' "$levels" "$(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }')"
done
rm -rf "$tmp"

for b in "$build"/bench/bench_*; do
  [[ -x "$b" ]] || continue
  echo "== $(basename "$b")"
  "$b"
done
echo "== study app frame timing"
"$(dirname "$0")/bench-study.sh" "$build"
