#!/usr/bin/env bash
# Retrains the shipped model, models/default.pt, from the shipped dataset: the one command that
# made it (docs/model.md, "Results"). Three cosine cycles, one thread each as measured: 32 epochs
# from new weights, then two warm restarts (--init) from the previous cycle's best snapshot,
# because each time the test error was still falling when the rate reached 0 (22.6 → 20.35 →
# 19.8 mm on unseen takes). About 75 + 75 + 50 min on a 2-core machine with other work beside it.
#   scripts/train-default-model.sh [BUILD] [OUT_DIR]
# writes OUT_DIR/default.pt (default OUT_DIR: models/, which holds the shipped files) and the
# logs OUT_DIR/default.cycle1.log.csv, default.cycle2.log.csv and default.log.csv (cycle 3).
set -euo pipefail
build=${1:-build}
out=${2:-models}
natlab="$build/natlab"
mkdir -p "$out"
common=(--dataset data/bandai-namco.npz --batch 64 --lr-schedule cosine --clip-grad 25000
        --threads 1)
# Cycle 1: the thesis figure's widths, linear up-sampling and the velocity loss (the defaults
# the issue-9 comparison chose), α ramped to 1 over 8 epochs.
"$natlab" train "${common[@]}" --out "$out/default.cycle1.pt" --epochs 32 --lr 1e-3 --ramp 8 \
  --seed 1 --upsample linear --velocity-weight 1 --channels 128 192 256 --final-channels 128
# Cycles 2 and 3: warm restarts at lower rates, α = 1 throughout (ramp 0).
"$natlab" train "${common[@]}" --out "$out/default.cycle2.pt" --init "$out/default.cycle1.pt" \
  --epochs 32 --lr 5e-4 --ramp 0 --seed 2
"$natlab" train "${common[@]}" --out "$out/default.pt" --init "$out/default.cycle2.pt" \
  --epochs 16 --lr 3e-4 --ramp 0 --seed 3
# The earlier cycles' models are intermediates (each next one records its start in
# `initialised_from`); only their logs are kept.
rm -f "$out"/default.cycle[12].pt "$out"/default.cycle[12].last.pt "$out/default.last.pt"
echo "wrote $out/default.pt and the logs $out/default.cycle1.log.csv, $out/default.cycle2.log.csv," \
  "$out/default.log.csv"
