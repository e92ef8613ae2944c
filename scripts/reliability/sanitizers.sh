#!/usr/bin/env bash
# Sanitizer builds, both must end with zero reports:
#   1. AddressSanitizer + UndefinedBehaviorSanitizer (GCC): library, CLI and every test; the whole ctest suite.
#   2. ThreadSanitizer (clang): the parallel parts (neighbour search, density and splatting, extraction,
#      batch runner, the batch CLI under SIGINT) with LLVM's libomp and its Archer tool, which tells
#      TSan about OpenMP's synchronisation (see docs/reliability.md).
#
#   scripts/reliability/sanitizers.sh            both
#   scripts/reliability/sanitizers.sh asan|tsan  one of them
# Build folders: build-asan, build-tsan (BUILD_ASAN / BUILD_TSAN override them).
set -euo pipefail
cd "$(dirname "$0")/../.."
which=${1:-all}
jobs=${JOBS:-$(nproc 2>/dev/null || echo 2)}
scripts/install-deps.sh --reliability

# Reports abort the process (exit code != 0), so any report fails its test.
# The ASan suite is built without the VTK reference, so the fast unwinder is enough. A build with
# VTK needs full malloc stacks (add fast_unwind_on_malloc=0 to ASAN_OPTIONS; about eight times
# slower): the fast unwinder stops inside VTK (built without frame pointers), and the leak
# suppressions for VTK match frames further up.
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
# Leak reports inside VTK only, each justified in the file.
export LSAN_OPTIONS="suppressions=$PWD/scripts/reliability/lsan.supp:print_suppressions=0"

start=$(date +%s)
if [[ $which == all || $which == asan ]]; then
  dir=${BUILD_ASAN:-build-asan}
  # GCC here: the test suite uses C++20 features clang 14 lacks (lambdas capturing structured bindings).
  CC=gcc CXX=g++ cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DSURFREC_SANITIZE=address,undefined -DSURFREC_WITH_VIEWER=OFF -DSURFREC_BUILD_BENCHMARKS=OFF \
    -DSURFREC_WITH_VTK=OFF -DSURFREC_WITH_OPENVDB=OFF > /dev/null
  cmake --build "$dir" --parallel "$jobs"
  ctest --test-dir "$dir" --output-on-failure --timeout 3000 --parallel "$jobs"
  echo "sanitizers: ASan+UBSan suite passed after $(( $(date +%s) - start )) s"
fi

if [[ $which == all || $which == tsan ]]; then
  dir=${BUILD_TSAN:-build-tsan}
  archer=$(clang++ -print-resource-dir)/../../libarcher.so
  [[ -f $archer ]] || archer=/usr/lib/llvm-14/lib/libarcher.so
  [[ -f $archer ]] || { echo "sanitizers: libarcher.so (package libomp-14-dev) not found"; exit 1; }
  # VTK and OpenMesh stay out: they are not instrumented and not parallel in surfrec.
  CC=clang CXX=clang++ cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DSURFREC_SANITIZE=thread -DSURFREC_WITH_VTK=OFF -DSURFREC_WITH_OPENMESH=OFF \
    -DSURFREC_WITH_VIEWER=OFF -DSURFREC_BUILD_BENCHMARKS=OFF -DSURFREC_WITH_OPENVDB=OFF > /dev/null
  # recon_test and neighbors_test use a C++20 feature clang 14 lacks (lambdas capturing structured
  # bindings); reliability_parallel_test runs every search, level set and extractor on 2 threads instead.
  parallel_tests="levelset_test batch_test reliability_parallel_test reliability_batch_interrupt_test cli_batch_kill_test"
  # shellcheck disable=SC2086
  cmake --build "$dir" --parallel "$jobs" --target surfrec levelset_test batch_test reliability_parallel_test
  export OMP_TOOL_LIBRARIES=$archer
  export TSAN_OPTIONS="halt_on_error=1:abort_on_error=1:second_deadlock_stack=1:ignore_noninstrumented_modules=1${TSAN_OPTIONS:+:$TSAN_OPTIONS}"
  export ARCHER_OPTIONS="verbose=1"
  regex="^($(echo "$parallel_tests" | tr ' ' '|'))\$"
  ctest --test-dir "$dir" --output-on-failure --timeout 3000 -R "$regex"
  echo "sanitizers: TSan parallel tests passed after $(( $(date +%s) - start )) s"
fi
