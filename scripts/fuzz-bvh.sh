#!/usr/bin/env bash
# Builds the BVH parser with libFuzzer + AddressSanitizer (clang from Debian) and fuzzes it.
# Usage: scripts/fuzz-bvh.sh [SECONDS]   (default 300). Crashes land in fuzz/crash-*.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-300}
command -v clang++-14 >/dev/null || { echo "needs clang-14 and libclang-rt-14-dev (apt-get install clang-14 libclang-rt-14-dev)" >&2; exit 1; }
out=build-fuzz
mkdir -p "$out" fuzz/corpus-run
clang++-14 -std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -I. \
  fuzz/bvh_fuzzer.cpp motion/bvh.cpp motion/kinematics.cpp motion/skeleton.cpp -o "$out/bvh_fuzzer"
# Seed corpus: the hand-written sample and the head of a real take.
cp fuzz/corpus/* fuzz/corpus-run/
"$out/bvh_fuzzer" -max_total_time="$seconds" -dict=fuzz/bvh.dict -max_len=4096 -timeout=5 \
  -artifact_prefix=fuzz/crash- -print_final_stats=1 fuzz/corpus-run
