#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan, build-fuzz/) and runs them.
#
#   scripts/reliability/fuzz.sh --smoke [TARGET...]        each target for SMOKE_SECONDS (default 60) s
#   scripts/reliability/fuzz.sh --runs N [TARGET...]       each target for exactly N executions (a campaign)
#   scripts/reliability/fuzz.sh --seconds S [TARGET...]    each target for S seconds (a campaign)
#   scripts/reliability/fuzz.sh --list                     the target names
#
# Targets: bgeo bgeo_gzip ply xyz vtk_legacy vtk_xml config frame_pattern (default: all).
# Each run starts from the committed seeds (tests/fuzz/corpus/TARGET) plus the working corpus of
# earlier runs (build-fuzz/corpus/TARGET, not committed); one process per target, FUZZ_JOBS targets at a
# time (default: one per core). Crashing inputs go to
# build-fuzz/findings/TARGET/; the log of each run to build-fuzz/logs/. One line per target is appended
# to build-fuzz/fuzz-results.tsv (date, target, mode, executions, seconds, result).
# Exit code 1 if any target found a crash, leak, timeout or out-of-memory input.
set -euo pipefail
cd "$(dirname "$0")/../.."
BUILD=${BUILD_FUZZ:-build-fuzz}
all_targets="bgeo bgeo_gzip ply xyz vtk_legacy vtk_xml config frame_pattern"
mode=""; runs=0; seconds=${SMOKE_SECONDS:-60}
targets=()
while (($#)); do
  case "$1" in
    --smoke) mode=smoke ;;
    --runs) mode=runs; runs=$2; shift ;;
    --seconds) mode=time; seconds=$2; shift ;;
    --list) echo "$all_targets"; exit 0 ;;
    -*) echo "fuzz.sh: unknown option $1" >&2; exit 2 ;;
    *) targets+=("$1") ;;
  esac
  shift
done
[[ -n $mode ]] || { sed -n '2,15p' "$0"; exit 2; }
((${#targets[@]})) || read -r -a targets <<< "$all_targets"

scripts/install-deps.sh --reliability > /dev/null
if [[ ! -f $BUILD/build.ninja ]]; then
  CC=clang CXX=clang++ cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DSURFREC_SANITIZE=address,undefined -DSURFREC_FUZZ=ON -DSURFREC_BUILD_TESTS=OFF \
    -DSURFREC_WITH_VIEWER=OFF -DSURFREC_BUILD_BENCHMARKS=OFF -DSURFREC_WITH_OPENVDB=OFF > /dev/null
fi
cmake --build "$BUILD" --parallel "${JOBS:-$(nproc 2>/dev/null || echo 2)}" --target fuzz_targets > /dev/null

# A small quarantine and short allocation stacks: the targets allocate on every input, and the
# defaults (256 MB quarantine, 30 frames per allocation) cost a third of their time. A finding is
# replayed with full stacks by running its target on the saved input.
asan_options="detect_leaks=1:abort_on_error=1:quarantine_size_mb=16:malloc_context_size=4${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
# Leak reports inside VTK are suppressed (justified in lsan.supp); their frames need full stacks.
export LSAN_OPTIONS="suppressions=$PWD/scripts/reliability/lsan.supp:print_suppressions=0"
mkdir -p "$BUILD/logs"
export ASAN_OPTIONS=$asan_options

# One target: its run, then its result line in $BUILD/logs/.result-TARGET.
run_target() {
  local t=$1 exe=$BUILD/tests/fuzz/fuzz_$1
  local result_file=$BUILD/logs/.result-$t
  if [[ ! -x $exe ]]; then printf "%-14s %12s %8s  %s\n" "$t" 0 0 "FOUND no target" > "$result_file"; return; fi
  local work=$BUILD/corpus/$t findings=$BUILD/findings/$t
  mkdir -p "$work" "$findings"
  local limit=(-max_total_time="$seconds")
  [[ $mode == runs ]] && limit=(-runs="$runs")
  local dict=()
  [[ -f tests/fuzz/dict/$t.dict ]] && dict=(-dict="tests/fuzz/dict/$t.dict")
  # Inputs up to 64 KB, the VTK targets up to 8 KB: their seeds are whole files of 16-32 KB, and
  # mutating those runs at a quarter of the speed without reaching more of the readers.
  local max_len=65536
  [[ $t == vtk_* ]] && max_len=8192
  local log
  log=$BUILD/logs/$t-$(date -u +%Y%m%dT%H%M%S).log
  local t0
  t0=$(date +%s)
  touch "$BUILD/logs/.start-$t"
  set +e
  "$exe" "$work" "tests/fuzz/corpus/$t" "${dict[@]}" "${limit[@]}" -max_len=$max_len -rss_limit_mb=2048 -timeout=30 \
    -print_final_stats=1 -artifact_prefix="$findings/" > "$log" 2>&1
  local rc=$?
  set -e
  local elapsed=$(( $(date +%s) - t0 )) execs found result
  execs=$(grep -o 'stat::number_of_executed_units: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*$' || echo 0)
  found=$(find "$findings" -type f -newer "$BUILD/logs/.start-$t" 2>/dev/null | head -1 || true)
  if [[ $rc -eq 0 && -z $found ]]; then result="ok"
  elif [[ $rc -eq 72 && -z $found ]]; then result="interrupted (log $log)"  # libFuzzer's exit code on SIGINT
  else result="FOUND ${found:-exit $rc} (log $log)"; fi
  printf "%-14s %12s %8s  %s\n" "$t" "${execs:-0}" "$elapsed" "$result" > "$result_file"
  printf "%s\t%s\t%s\t%s\t%s\t%s\n" "$(date -u +%FT%TZ)" "$t" "$mode" "${execs:-0}" "$elapsed" "$result" >> "$BUILD/fuzz-results.tsv"
}

# Each libFuzzer process is single-threaded: the targets run FUZZ_JOBS at a time (default: one per
# core), each with a core of its own, so the smoke test takes a fraction of the sum of its runs.
jobs_max=${FUZZ_JOBS:-$(nproc 2>/dev/null || echo 2)}
for t in "${targets[@]}"; do
  rm -f "$BUILD/logs/.result-$t"
  while (( $(jobs -rp | wc -l) >= jobs_max )); do wait -n || true; done
  run_target "$t" &
done
wait
failed=0
printf "%-14s %12s %8s  %s\n" target executions seconds result
for t in "${targets[@]}"; do
  cat "$BUILD/logs/.result-$t"
  grep -q "  ok$\|  interrupted" "$BUILD/logs/.result-$t" || failed=1
done
exit $failed
