#!/usr/bin/env bash
# The sampling rules side by side on a model (docs/model.md, "Sampling"): fits the mixture prior
# into a copy of MODEL (full and diagonal covariances), runs `natlab evaluate` for prior,
# aggregate and mixture with the same samples and seed, and prints the table of docs/model.md.
#   scripts/measure-sampling.sh [BUILD] [MODEL] [DATASET] [OUT_DIR] [SAMPLES]
# Defaults: build, models/default.pt, data/bandai-namco.npz, out/sampling, 300. MODEL itself is
# never written. About 1 min per evaluate and 2 min per fit on a 2-core machine.
set -euo pipefail
build=${1:-build}
model=${2:-models/default.pt}
dataset=${3:-data/bandai-namco.npz}
out=${4:-out/sampling}
samples=${5:-300}
natlab="$build/natlab"
mkdir -p "$out"
for cov in full diag; do
  "$natlab" prior fit "$model" --dataset "$dataset" --covariance "$cov" --threads 1 \
    --out "$out/mixture-$cov.pt" > "$out/fit-$cov.json"
done
run() {  # NAME MODEL RULE
  "$natlab" evaluate --model "$2" --dataset "$dataset" --sampling "$3" --samples "$samples" \
    --seed 1 --threads 1 > "$out/eval-$1.json"
}
run prior "$model" prior
run aggregate "$model" aggregate
run mixture-full "$out/mixture-full.pt" mixture
run mixture-diag "$out/mixture-diag.pt" mixture
/usr/bin/python3 "$(dirname "$0")/sampling-table.py" "$out"/eval-{prior,aggregate,mixture-full,mixture-diag}.json
