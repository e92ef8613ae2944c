#!/usr/bin/env bash
# Batch throughput on the 20 damsmall frames: `surfrec batch` with 1 and 2 threads against
# running `surfrec frame` on the frames one after another.
#   scripts/bench/batch_throughput.sh [BUILD_DIR] [REPEAT]
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-$root/build}; repeat=${2:-3}
surfrec=$build/cli/surfrec
data=${SURFREC_SHARED_DATA:-$root/../shared/data}/sph/damsmall/bgeo
work=$(mktemp -d /tmp/surfrec-batch-bench.XXXXXX)
cp "$data"/ParticleData_Fluid_*.bgeo "$work/"
config=$root/configs/damsmall.json

best() {  # best REPEAT CMD...: best wall time in seconds
  local b=""
  for _ in $(seq 1 "$1"); do
    local t0 t1; t0=$(date +%s.%N); "${@:2}" > /dev/null; t1=$(date +%s.%N)
    b=$(python3 -c "t=$t1-$t0; b='$b'; print(min(t, float(b)) if b else t)")
  done
  echo "$b"
}
sequential() {
  for f in $(seq 1 20); do "$surfrec" frame "$config" --folder "$work" --frame "$f" --threads "$1" --quiet; done
}
seq1=$(best "$repeat" sequential 1)
seq2=$(best "$repeat" sequential 2)
b1=$(best "$repeat" "$surfrec" batch "$config" --folder "$work" --threads 1 --force --quiet)
b2=$(best "$repeat" "$surfrec" batch "$config" --folder "$work" --threads 2 --force --quiet)
python3 - "$seq1" "$seq2" "$b1" "$b2" <<'PY'
import sys
s1, s2, b1, b2 = map(float, sys.argv[1:])
print("| run (20 damsmall frames, r = 0.016, l = 2, c = 1, t = 0.6) | wall s | frames/s | vs. frames one after another, 2 threads |")
print("|---|---|---|---|")
for name, t in [("`surfrec frame` x 20, one after another, 1 thread", s1),
                ("`surfrec frame` x 20, one after another, 2 threads", s2),
                ("`surfrec batch --threads 1`", b1), ("`surfrec batch --threads 2`", b2)]:
    print(f"| {name} | {t:.2f} | {20 / t:.1f} | {s2 / t:.2f}x |")
PY
rm -rf "$work"
