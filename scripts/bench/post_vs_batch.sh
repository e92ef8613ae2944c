#!/usr/bin/env bash
# `surfrec post` with the default decimation on the 20 raw damsmall meshes at c = 0.5, against
# `surfrec batch` reconstructing the frames with the same step: wall times (median of REPEAT),
# per-frame stage times from the sidecars (median over the frames of the last run), and whether
# both give the same meshes.
#   scripts/bench/post_vs_batch.sh [BUILD_DIR] [REPEAT] [THREADS]
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-$root/build}; repeat=${2:-3}; threads=${3:-2}
surfrec=$build/cli/surfrec
data=${SURFREC_SHARED_DATA:-$root/../shared/data}/sph/damsmall/bgeo
config=$root/configs/damsmall.json
work=$(mktemp -d /tmp/surfrec-post-bench.XXXXXX)
trap 'rm -rf "$work"' EXIT
decimate='postprocess=[{"type":"decimate"}]'

"$surfrec" batch "$config" --folder "$data" --set cube_size=0.5 --output-dir "$work/raw" --threads "$threads" --quiet
median() {  # median REPEAT CMD...: median wall time in seconds
  local times=()
  for _ in $(seq 1 "$1"); do
    local t0 t1; t0=$(date +%s.%N); "${@:2}" > /dev/null; t1=$(date +%s.%N)
    times+=("$(python3 -c "print($t1 - $t0)")")
  done
  python3 -c "import statistics, sys; print(statistics.median(map(float, sys.argv[1:])))" "${times[@]}"
}
post=$(median "$repeat" "$surfrec" post "$config" --folder "$work/raw" --set cube_size=0.5 --set "$decimate" \
  --output-dir "$work/post" --threads "$threads" --force --quiet)
batch=$(median "$repeat" "$surfrec" batch "$config" --folder "$data" --set cube_size=0.5 --set "$decimate" \
  --output-dir "$work/batch" --threads "$threads" --force --quiet)
echo "post $post s, batch $batch s (median of $repeat)"
python3 - "$work" "$post" "$batch" "$threads" <<'PY'
import json, statistics, sys
from pathlib import Path
work, post, batch, threads = Path(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
posted = {int(p.name.split("_")[2]): json.loads(p.read_text()) for p in (work / "post").glob("ParticleData_*_post_*.json")}
batched = {int(p.name.split("_")[2]): json.loads(p.read_text()) for p in (work / "batch").glob("ParticleData_*_surface_*.json")}
raw = {int(p.name.split("_")[2]): json.loads(p.read_text()) for p in (work / "raw").glob("ParticleData_*_surface_*.json")}
assert sorted(posted) == sorted(batched) == list(range(1, 21)), (sorted(posted), sorted(batched))
same = sum(posted[f]["metrics"]["triangles"] == batched[f]["metrics"]["triangles"] and
           posted[f]["metrics"]["vertices"] == batched[f]["metrics"]["vertices"] for f in posted)
def med(values): return statistics.median(values)
stage = lambda s, name: s["metrics"]["stages"].get(name, 0.0)
recon_stages = lambda s: sum(t for n, t in s["metrics"]["stages"].items() if n not in ("read", "write") and not n.startswith("post:"))
mesh_mb = med([s["mesh_bytes"] / 2**20 for s in raw.values()])
tri_in = sum(s["metrics"]["triangles"] for s in raw.values()); tri_out = sum(s["metrics"]["triangles"] for s in posted.values())
print(f"| run (20 damsmall frames, r = 0.016, l = 2, c = 0.5, t = 0.6, decimate defaults, {threads} threads) | wall s (median of 3) |")
print("|---|---|")
print(f"| `surfrec post` on the raw meshes | {post:.2f} |")
print(f"| `surfrec batch` with the same step | {batch:.2f} |")
print(f"| ratio batch / post | {batch / post:.2f} |")
print()
print("| per frame (median of the 20, last run) | `surfrec post` | `surfrec batch` |")
print("|---|---|---|")
print(f"| read (mesh {mesh_mb:.1f} MB binary VTK / particles bgeo) | {med([stage(s, 'read') for s in posted.values()]):.3f} s | {med([stage(s, 'read') for s in batched.values()]):.3f} s |")
print(f"| reconstruction (neighbour search .. extraction) | — | {med([recon_stages(s) for s in batched.values()]):.3f} s |")
print(f"| post:decimate | {med([stage(s, 'post:decimate') for s in posted.values()]):.3f} s | {med([stage(s, 'post:decimate') for s in batched.values()]):.3f} s |")
print(f"| write | {med([stage(s, 'write') for s in posted.values()]):.3f} s | {med([stage(s, 'write') for s in batched.values()]):.3f} s |")
print(f"| whole frame | {med([s['metrics']['seconds'] for s in posted.values()]):.3f} s | {med([s['metrics']['seconds'] for s in batched.values()]):.3f} s |")
print()
print(f"triangles {tri_in:,} -> {tri_out:,}; frames with the same vertex and triangle counts as the batch: {same} / 20")
PY
