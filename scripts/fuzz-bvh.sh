#!/usr/bin/env bash
# Builds the BVH parser's libFuzzer target (CMake: NATLAB_FUZZ=ON with clang, AddressSanitizer +
# UndefinedBehaviorSanitizer) in build-fuzz/ and fuzzes it.
# Usage: scripts/fuzz-bvh.sh [SECONDS]   (default 300). Crashes land in fuzz/crash-*.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-300}
command -v clang++-14 >/dev/null || { echo "needs clang-14 and libclang-rt-14-dev (apt-get install clang-14 libclang-rt-14-dev)" >&2; exit 1; }
out=${NATLAB_FUZZ_BUILD:-build-fuzz}
cmake -S . -B "$out" -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DNATLAB_FUZZ=ON -DNATLAB_SANITIZE=address >/dev/null
cmake --build "$out" -j"${JOBS:-$(nproc)}" --target bvh_fuzzer
# Seed corpus: the hand-written sample and the head of a real take.
mkdir -p fuzz/corpus-run
cp fuzz/corpus/* fuzz/corpus-run/
"$out/fuzz/bvh_fuzzer" -max_total_time="$seconds" -dict=fuzz/bvh.dict -max_len=4096 -timeout=5 \
  -artifact_prefix=fuzz/crash- -print_final_stats=1 fuzz/corpus-run
