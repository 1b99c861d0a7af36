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
# DataLog.* (rows and session files under write errors, and the two that SIGKILL a forked writer:
# they pass under TSan since the kill delay counts from the writer's first confirmed row; before
# that the kill landed before TSan's slower child had written anything).
tsan_tests='^(Dataset|DatasetCli|Video|DataLog)\.|PresentsRenderedVideos'

# Suites whose fixture (SetUpTestSuite) makes something costly: ModelCli trains a model on a
# subset of the shipped dataset, StudyApp builds a stimulus set with libtorch. CTest starts one
# process per test, so under ASan that fixture would run once per test (ModelCli: 15 times, a
# minute or more each on 2 cores); in the ASan run each of these suites runs as one process.
asan_once=(test_generator:ModelCli test_experiment:StudyApp)

configure_and_build() {  # build dir, sanitizer, targets ("" for all)
  local dir=$1 sanitizer=$2 targets=$3
  # Warnings are not errors here: with sanitizers GCC 12 warns falsely (-Wmaybe-uninitialized
  # inside <regex>); the ordinary build checks warnings.
  # -O1 -g1 (line tables: the reports' stacks keep file:line) compiles in half the time of
  # RelWithDebInfo's -O2 -g (generator/training.cpp under ASan + UBSan: 39 s against 74 s).
  cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
    -DNATLAB_SANITIZE="$sanitizer" -DNATLAB_WERROR=OFF -DNATLAB_BENCH=OFF >/dev/null
  cmake --build "$dir" -j"$jobs" ${targets:+--target $targets}
}

test_address() {  # the whole suite in build-asan/
  local dir=$PWD/build-asan rc=0 exclude="" names part pids=()
  # Mesa's driver stays mapped to the end of each process (scripts/sanitizers/
  # keep_mesa_driver.cpp says why); built without sanitizers, so ASan is told not to insist on
  # coming first in the library list.
  c++ -shared -fPIC -O2 -o "$dir/keep_mesa_driver.so" "$supp/keep_mesa_driver.cpp" -ldl
  export LD_PRELOAD=$dir/keep_mesa_driver.so ASAN_OPTIONS=$ASAN_OPTIONS:verify_asan_link_order=0
  # CTest leaves out exactly the tests those processes run (full names, as gtest lists them).
  for part in "${asan_once[@]}"; do
    names=$("$dir/tests/${part%:*}" --gtest_list_tests --gtest_filter="${part#*:}.*" |
      sed -n 's/^  \([^ ]*\).*/\1/p' | paste -sd'|')
    exclude+="${exclude:+|}^${part#*:}\\.($names)\$"
  done
  (cd "$dir" && ctest --output-on-failure -j"$jobs" -E "$exclude") || rc=$?
  for part in "${asan_once[@]}"; do
    (cd "$dir/tests" && ./"${part%:*}" --gtest_filter="${part#*:}.*" >"$dir/${part#*:}.log" 2>&1) &
    pids+=($!)
  done
  local i=0
  for part in "${asan_once[@]}"; do
    if wait "${pids[i]}"; then
      echo "${part#*:} (one process): $(grep -E '^\[  PASSED  \]' "$dir/${part#*:}.log")"
    else
      rc=1
      cat "$dir/${part#*:}.log"
      echo "${part#*:} (one process) FAILED: $dir/${part#*:}.log"
    fi
    i=$((i + 1))
  done
  unset LD_PRELOAD
  return "$rc"
}

run_part() {  # sanitizer: build, then test, each timed
  local t0=$SECONDS t1 rc=0
  case $1 in
    address) configure_and_build build-asan address "" ;;
    thread) configure_and_build build-tsan thread "$tsan_targets" ;;
  esac
  t1=$SECONDS
  case $1 in
    address) test_address || rc=$? ;;
    thread) (cd build-tsan && ctest --output-on-failure -j"$jobs" -R "$tsan_tests") || rc=$? ;;
  esac
  echo "sanitize $1: build $((t1 - t0)) s, tests $((SECONDS - t1)) s, exit $rc"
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
  address | thread) run_part "$what" || status=1 ;;
  all)
    run_part address || status=1
    run_part thread || status=1
    ;;
  *) echo "usage: $0 [address|thread|all]" >&2; exit 2 ;;
esac
exit "$status"
