#!/usr/bin/env bash
# The decimate step's two implementations ("qem", surfrec's own, and "openmesh") side by side:
# decimation to 25 % within half a cube of large reconstructed meshes, time and memory of the step,
# mean distance and sampled Hausdorff distance to the raw mesh (docs/benchmarks.md).
#   scripts/bench/decimate_vs_openmesh.sh [BUILD_DIR] [REPEAT]
# Meshes: dam320k at cube size 0.5 (1.16M triangles) and dam1m at cube size 0.63 (about 1.5M),
# generated from build/bench-data (scripts/bench/vs_splashsurf.py makes the particle files).
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build}
repeat=${2:-3}
data=$build/bench-data
out=$build/bench-decimate
mkdir -p "$out"
threads=${THREADS:-2}
# The allocator settings `surfrec frame`, `batch` and `post` restart themselves with on Linux
# (platform::restart_with_tuned_allocator): the step is measured as those commands run it.
# SURFREC_MALLOC=default measures with glibc's defaults instead.
if [[ ${SURFREC_MALLOC:-} != default && -z ${GLIBC_TUNABLES:-} ]]; then
  export GLIBC_TUNABLES=glibc.malloc.hugetlb=1:glibc.malloc.top_pad=2097152:glibc.malloc.mmap_threshold=4194304
fi

mesh() {  # name particles r c
  local name=$1 particles=$2 r=$3 c=$4
  [[ -f $out/$name.ply ]] || "$build/cli/surfrec" frame -i "$particles" --set particle_radius="$r" \
    --set cube_size="$c" -o "$out/$name.ply" -q --threads "$threads"
}
[[ -f $data/dam320k.vtk && -f $data/dam1m.vtk ]] ||
  { echo "missing $data/dam320k.vtk or dam1m.vtk: run scripts/bench/vs_splashsurf.py once to generate them"; exit 1; }
mesh dam320k-c0.5 "$data/dam320k.vtk" 0.0065 0.5
mesh dam1m-c0.63 "$data/dam1m.vtk" 0.025 0.63

run() {  # mesh cube_world method
  for ((k = 0; k < repeat; ++k)); do
    OMP_NUM_THREADS=$threads "$build/tests/bench/surfrec_decimate_compare" "$out/$1.ply" "$2" 0.25 0.5 "$3"
  done
}
{
  run dam320k-c0.5 0.00325 qem
  run dam320k-c0.5 0.00325 openmesh
  run dam1m-c0.63 0.01575 qem
  run dam1m-c0.63 0.01575 openmesh
} | tee "$out/results.jsonl"
python3 - "$out/results.jsonl" <<'EOF'
import json, statistics, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
groups = {}
for r in rows:
    groups.setdefault((r["triangles_in"], r["method"]), []).append(r)
print("| mesh triangles | method | step time (median) | step peak MB | triangles out | mean dist (cubes) | Hausdorff (cubes) | volume change | closed manifold |")
print("|---|---|---|---|---|---|---|---|---|")
for (tris, method), rs in groups.items():
    t = statistics.median(r["seconds"] for r in rs)
    m = statistics.median(r["step_peak_mb"] for r in rs)
    r = rs[0]
    print(f"| {tris:,} | {method} | {t:.2f} s | {m:.0f} | {r['triangles_out']:,} | {r['mean_distance_cubes']:.4f} | "
          f"{r['hausdorff_cubes']:.3f} | {r['volume_change_percent']:+.3f} % | {r['closed_manifold']} |")
EOF
