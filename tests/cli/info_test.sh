#!/usr/bin/env bash
# `surfrec info` on meshes from every writer: the same vertices, triangles and topology as the
# mesh the reconstruction reported, whatever the format; particle files stay particles.
#   info_test.sh SURFREC WORKDIR
set -euo pipefail
surfrec=$1
work=$2
rm -rf "$work"
mkdir -p "$work"
"$surfrec" generate -o "$work" -n 1 > /dev/null
for ext in vtk ply vtp obj; do
  "$surfrec" frame -i "$work/splash_1.bgeo" --set cube_size=0.75 -o "$work/mesh.$ext" --json > "$work/frame_$ext.json"
  "$surfrec" info --json "$work/mesh.$ext" > "$work/info_$ext.json"
done
"$surfrec" info --json "$work/splash_1.bgeo" > "$work/info_particles.json"
# A mesh named like the configuration (its metrics would be mesh.json): refused, the file untouched.
echo '{"cube_size": 0.75}' > "$work/same.json"
if "$surfrec" frame "$work/same.json" -i "$work/splash_1.bgeo" -o "$work/same.ply" 2> "$work/same.err"; then
  echo "a mesh whose metrics would overwrite the configuration was written" >&2; exit 1
fi
grep -q "would overwrite the configuration" "$work/same.err"
[ "$(cat "$work/same.json")" = '{"cube_size": 0.75}' ] || { echo "the configuration was overwritten" >&2; exit 1; }
[ ! -e "$work/same.ply" ] || { echo "a mesh was written" >&2; exit 1; }
/usr/bin/python3 - "$work" <<'PY'
import json, sys
from pathlib import Path
work = Path(sys.argv[1])
first = None
for ext in ("vtk", "ply", "vtp", "obj"):
    frame = json.loads((work / f"frame_{ext}.json").read_text())
    info = json.loads((work / f"info_{ext}.json").read_text())
    assert info["kind"] == "mesh", (ext, info["kind"])
    assert info["vertices"] == frame["vertices"] and info["triangles"] == frame["triangles"], (ext, info, frame)
    assert info["closed_manifold"] and info["boundary_edges"] == 0 and info["nonmanifold_edges"] == 0, (ext, info)
    assert info["volume"] > 0 and info["area"] > 0, (ext, info)
    # Euler characteristic 2 per component of genus 0: at most 2 · components.
    assert info["euler_characteristic"] <= 2 * info["components"], (ext, info)
    key = {k: info[k] for k in ("vertices", "triangles", "components", "euler_characteristic", "edges")}
    first = first or key
    assert key == first, (ext, key, first)
particles = json.loads((work / "info_particles.json").read_text())
assert particles["kind"] == "particles" and particles["particles"] > 1000, particles
print("info_test: vtk, ply, vtp and obj agree:", first)
PY
