#!/usr/bin/env bash
# Cost of the .vdb output against a .ply mesh: damsmall frame 12 at two cube sizes, whole process,
# median of REPEAT runs (wall s, peak RSS MB, the level_set_samples and write stages, file MB).
#   scripts/bench/vdb_output.sh [BUILD_DIR] [DAMSMALL_FOLDER]
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build}
data=${2:-../shared/data/sph/damsmall/bgeo}
repeat=${REPEAT:-3}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "| cube size | output | wall s | peak RSS MB | level_set_samples s | write s | file MB |"
echo "|---|---|---|---|---|---|---|"
for cube in 1 0.5; do
  for ext in ply vdb; do
    for ((i = 0; i < repeat; ++i)); do
      /usr/bin/time -f "%e %M" -o "$tmp/time" "$build/cli/surfrec" frame configs/damsmall.json --folder "$data" \
        --frame 12 --set cube_size=$cube --output "$tmp/out.$ext" --threads 2 --json > "$tmp/metrics.json"
      /usr/bin/python3 - "$tmp" "$ext" >> "$tmp/runs_${cube}_$ext" <<'PY'
import json, os, sys
tmp, ext = sys.argv[1], sys.argv[2]
stages = json.load(open(f"{tmp}/metrics.json"))["stages"]
wall, rss_kb = open(f"{tmp}/time").read().split()
print(wall, int(rss_kb) / 1024, stages.get("level_set_samples", 0), stages["write"], os.path.getsize(f"{tmp}/out.{ext}") / 2**20)
PY
    done
    /usr/bin/python3 - "$tmp/runs_${cube}_$ext" "$cube" "$ext" <<'PY'
import statistics, sys
rows = [list(map(float, line.split())) for line in open(sys.argv[1])]
med = [statistics.median(col) for col in zip(*rows)]
print(f"| {sys.argv[2]} r | .{sys.argv[3]} | {med[0]:.2f} | {med[1]:.0f} | {med[2]:.3f} | {med[3]:.3f} | {med[4]:.1f} |")
PY
  done
done
