#!/usr/bin/env bash
# The test suite under sanitizers, each in its own build folder (CMake NATLAB_SANITIZE):
#   address  the whole suite under AddressSanitizer + UndefinedBehaviorSanitizer (build-asan/)
#   thread   the threaded paths under ThreadSanitizer (build-tsan/): the dataset builder's
#            worker threads, the render pipeline and natlab render's job pool, the data log
# Usage: scripts/sanitize.sh [address|thread|all]   (default all). Prints each part's time.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=${JOBS:-$(nproc)}
what=${1:-all}
supp=$PWD/scripts/sanitizers

# The tests that run threads of ours (ctest -R): Dataset* (natlab dataset build and the builder),
# Video.* (render thread + encoder), StudyApp.PresentsRenderedVideos… (natlab render's pool),
# DataLog.* (rows and session files under write errors) but not its two fork-and-kill tests:
# under TSan the forked writer confirmed nothing before the kill in any round, so they would
# prove nothing (they run in the ordinary and the ASan suites).
tsan_tests='^(Dataset|DatasetCli|Video|DataLog)\.|PresentsRenderedVideos'
tsan_skip='^DataLog\.(KillAtAnyMoment|SessionJsonIsWrittenAtomically)'

build_and_test() {  # build dir, sanitizer, targets ("" for all), ctest arguments...
  local dir=$1 sanitizer=$2 targets=$3
  shift 3
  local t0=$SECONDS
  # Warnings are not errors here: with sanitizers GCC 12 warns falsely (-Wmaybe-uninitialized
  # inside <regex>); the ordinary build checks warnings.
  cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DNATLAB_SANITIZE="$sanitizer" -DNATLAB_WERROR=OFF \
    -DNATLAB_BENCH=OFF >/dev/null
  cmake --build "$dir" -j"$jobs" ${targets:+--target $targets}
  local t1=$SECONDS rc=0
  (cd "$dir" && ctest --output-on-failure -j"$jobs" "$@") || rc=$?
  echo "sanitize $sanitizer: build $((t1 - t0)) s, tests $((SECONDS - t1)) s, ctest exit $rc"
  return "$rc"
}

# Reports are fatal (non-zero exit, so the test fails) and come with a stack.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$supp/lsan.supp:print_suppressions=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export TSAN_OPTIONS=${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1:suppressions=$supp/tsan.supp}

# TSan builds only what those tests run: their test programs and natlab with its helpers.
tsan_targets="test_motion test_stimuli test_experiment natlab"

status=0
case $what in
  address) build_and_test build-asan address "" || status=1 ;;
  thread) build_and_test build-tsan thread "$tsan_targets" -R "$tsan_tests" -E "$tsan_skip" || status=1 ;;
  all)
    build_and_test build-asan address "" || status=1
    build_and_test build-tsan thread "$tsan_targets" -R "$tsan_tests" -E "$tsan_skip" || status=1
    ;;
  *) echo "usage: $0 [address|thread|all]" >&2; exit 2 ;;
esac
exit "$status"
