#!/usr/bin/env bash
# Retrains the shipped model, models/default.pt, from the shipped dataset: the one command that
# made it (docs/model.md, "Results"). Five cosine cycles, one thread each as measured: 32 epochs
# from new weights, then warm restarts (--init) from the previous cycle's best snapshot, because
# each time the test error was still falling when the rate reached 0 (22.6 → 20.35 → 19.8 mm on
# unseen takes); cycles 4 and 5 train without time-reversed copies (--no-augment), which taught
# the model that walking backwards is as common as walking forwards. Then the mixture prior is
# fitted (natlab prior fit). About 75 + 75 + 50 + 25 + 10 min on a 2-core machine.
#   scripts/train-default-model.sh [BUILD] [OUT_DIR]
# writes OUT_DIR/default.pt (default OUT_DIR: models/, which holds the shipped files) and the
# logs OUT_DIR/default.cycle{1,2,3,4}.log.csv and default.log.csv (cycle 5).
# Cycles 1-3 of the shipped model ran on the dataset of linear resampling, cycle 4 on one of
# Lanczos resampling without the half-frame offset, cycle 5 on the shipped one; run from scratch,
# this script trains every cycle on the shipped dataset, so its figures differ a little.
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
"$natlab" train "${common[@]}" --out "$out/default.cycle3.pt" --init "$out/default.cycle2.pt" \
  --epochs 16 --lr 3e-4 --ramp 0 --seed 3
# Cycles 4 and 5: forward motion only (mirrored copies stay).
"$natlab" train "${common[@]}" --out "$out/default.cycle4.pt" --init "$out/default.cycle3.pt" \
  --epochs 20 --lr 3e-4 --ramp 0 --seed 4 --no-augment
"$natlab" train "${common[@]}" --out "$out/default.pt" --init "$out/default.cycle4.pt" \
  --epochs 8 --lr 2e-4 --ramp 0 --seed 5 --no-augment
# The mixture prior the shipped protocol samples from (train fits one too; this states it).
"$natlab" prior fit "$out/default.pt" --dataset data/bandai-namco.npz --covariance full --threads 1
# The earlier cycles' models are intermediates (each next one records its start in
# `initialised_from`); only their logs are kept.
rm -f "$out"/default.cycle[1234].pt "$out"/default.cycle[1234].last.pt "$out/default.last.pt"
echo "wrote $out/default.pt and the logs $out/default.cycle{1,2,3,4}.log.csv, $out/default.log.csv"
