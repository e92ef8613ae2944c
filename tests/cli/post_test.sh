#!/usr/bin/env bash
# `surfrec post` end to end: raw meshes from `surfrec batch`, post-processed with smoothing and
# decimation, equal to a batch that ran the same steps; a corrupt mesh exits 3 while the others
# are written; a rerun skips; a step that needs particles without them is an error naming the step.
#   post_test.sh SURFREC WORKDIR
set -euo pipefail
surfrec=$1
work=$2
rm -rf "$work"
mkdir -p "$work"
"$surfrec" generate -o "$work" -n 3 > /dev/null
steps='postprocess=[{"type":"taubin","params":{"iterations":4}},{"type":"decimate","params":{"ratio":0.3}}]'
"$surfrec" batch --folder "$work" --set cube_size=0.75 -o "$work/raw" --threads 2 -q
"$surfrec" batch --folder "$work" --set cube_size=0.75 --set "$steps" -o "$work/ref" --threads 2 -q

# A corrupt mesh named like the others: reported, exit 3, the others written, nothing half-written.
raw_mesh=$(ls "$work"/raw/splash_1_surface_*.vtk)
corrupt=${raw_mesh/splash_1_/splash_4_}
head -c 300 "$raw_mesh" > "$corrupt"
set +e
"$surfrec" post --folder "$work/raw" --set cube_size=0.75 --set "$steps" -o "$work/post" --threads 2 > "$work/post1.txt"
code=$?
set -e
test "$code" -eq 3 || { echo "post with a corrupt mesh: exit $code, expected 3"; cat "$work/post1.txt"; exit 1; }
grep -q "3 done, 0 skipped (current), 1 failed" "$work/post1.txt"
grep -q "splash_4_surface_.*vtk" "$work/post1.txt"
test "$(ls "$work"/post/splash_*_post_*.vtk | wc -l)" -eq 3
test -z "$(ls "$work"/post | grep -e '\.tmp-' -e '^splash_4' || true)"

# A rerun skips the current outputs (and still reports the corrupt one).
set +e
"$surfrec" post --folder "$work/raw" --set cube_size=0.75 --set "$steps" -o "$work/post" --threads 2 > "$work/post2.txt"
code=$?
set -e
test "$code" -eq 3
grep -q "0 done, 3 skipped (current), 1 failed" "$work/post2.txt"
rm "$corrupt"

# The post-processed meshes equal the batch that ran the steps itself (counts and positions).
for f in 1 2 3; do
  "$surfrec" info --json "$work"/post/splash_${f}_surface_*_post_*.vtk > "$work/post_$f.json"
  "$surfrec" info --json "$work"/ref/splash_${f}_surface_*.vtk > "$work/ref_$f.json"
done
/usr/bin/python3 - "$work" <<'PY'
import json, sys
from pathlib import Path
work = Path(sys.argv[1])
for f in (1, 2, 3):
    post = json.loads((work / f"post_{f}.json").read_text())
    ref = json.loads((work / f"ref_{f}.json").read_text())
    for key in ("vertices", "triangles", "bounds", "volume", "area", "components"):
        assert post[key] == ref[key], (f, key, post[key], ref[key])
summary = json.loads(next((work / "post").glob("surfrec_post_*.json")).read_text())
assert (summary["skipped"], summary["failed"]) == (3, 1), summary  # the rerun's
assert [s["type"] for s in summary["post_steps"]] == ["taubin", "decimate"], summary["post_steps"]
print("post_test: post = batch with the same steps for frames 1-3")
PY

# Neighbour-count weighting needs the particles: a mesh without its sidecar fails with the reason,
# --particles makes it work.
weighted='postprocess=[{"type":"laplacian","params":{"weighting":"neighbor_count"}}]'
mkdir -p "$work/bare"
cp "$raw_mesh" "$work/bare/"
bare_mesh="$work/bare/$(basename "$raw_mesh")"
if "$surfrec" post --input "$bare_mesh" --set cube_size=0.75 --set "$weighted" 2> "$work/err.txt" > /dev/null; then
  echo "post without particles succeeded"; exit 1
fi
grep -q "laplacian (postprocess step 1) needs the particles of the mesh" "$work/err.txt"
grep -q -- "--particles" "$work/err.txt"
"$surfrec" post --input "$bare_mesh" --set cube_size=0.75 --set "$weighted" --particles "$work/splash_1.bgeo" \
  --output "$work/bare/weighted.ply" > /dev/null
test -s "$work/bare/weighted.ply" && test -s "$work/bare/weighted.json"
echo "post_test: ok"
