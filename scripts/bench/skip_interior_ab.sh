#!/usr/bin/env bash
# The interior proof on and off, same binary, 2 threads, 3 runs each (print all three; take the
# median): total s / classification s / splat s / peak RSS MB / blocks evaluated / blocks reached /
# blocks proven inside. Inputs: the generated frames of scripts/bench/vs_splashsurf.py (build/bench-data).
#   scripts/bench/skip_interior_ab.sh [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build}
S=$build/cli/surfrec; C=configs/default.json; B=$build/bench-data
run() {  # name input r c
  for skip in false true; do
    results=()
    for _ in 1 2 3; do
      out=$("$S" frame "$C" --input "$2" --set particle_radius="$3" --set cube_size="$4" \
            --set level_set.params.skip_interior=$skip --output /tmp/skip_ab.ply --threads 2 --json)
      results+=("$(python3 -c "import json,sys; d=json.loads(sys.argv[1]); st=d['stages']; print(f\"{d['seconds']:.3f}/{st.get('classification',0):.3f}/{st['splat']:.3f}/{d['peak_rss_bytes']/2**20:.0f}/{d['grid_blocks']}/{d['field_blocks']}/{d['proven_inside_blocks']}\")" "$out")")
    done
    echo "$1 skip_interior=$skip ${results[*]}"
  done
}
run pool100-c1.0 "$B/pool100.vtk" 0.01 1.0
run pool25-c1.0 "$B/pool25.vtk" 0.01 1.0
run dam320k-c0.5 "$B/dam320k.vtk" 0.0065 0.5
run dam1m-c1.0 "$B/dam1m.vtk" 0.025 1.0
run pool25-c0.3 "$B/pool25.vtk" 0.01 0.3
rm -f /tmp/skip_ab.ply /tmp/skip_ab.json
