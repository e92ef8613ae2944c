#!/usr/bin/env bash
# Executions per fuzz target summed over every run logged in build-fuzz/logs/ (smoke runs, campaigns,
# interrupted runs), and the findings on record.   scripts/reliability/fuzz_totals.sh [BUILD_FUZZ]
set -euo pipefail
cd "$(dirname "$0")/../.."
BUILD=${1:-${BUILD_FUZZ:-build-fuzz}}
printf "%-14s %5s %12s  %s\n" target runs executions findings
for t in $(scripts/reliability/fuzz.sh --list); do
  runs=0 total=0
  for log in "$BUILD"/logs/"$t"-*.log; do
    [[ -f $log ]] || continue
    n=$(grep -o 'stat::number_of_executed_units: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*$' || true)
    [[ -n $n ]] || n=$(grep -o '^#[0-9]*' "$log" | tail -1 | tr -d '#' || true)  # crashed: the last status line
    runs=$((runs + 1)); total=$((total + ${n:-0}))
  done
  findings=$(find "$BUILD/findings/$t" -type f 2> /dev/null | wc -l)
  printf "%-14s %5d %12d  %d\n" "$t" "$runs" "$total" "$findings"
done
