#!/usr/bin/env bash
# End-to-end test of `surfrec slurm` on a real one-node Slurm: the 20 damsmall frames as a job
# array of 2 tasks plus the dependent summary job; then one frame is corrupted and the
# resubmitted array must report exactly that frame as failed.
#   scripts/slurm/ci-slurm-test.sh [BUILD_DIR]
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-$root/build}
surfrec=$build/cli/surfrec
data=${SURFREC_SHARED_DATA:-$root/../shared/data}/sph/damsmall/bgeo
[ -x "$surfrec" ] || { echo "ci-slurm-test: $surfrec not built" >&2; exit 1; }
if [ ! -d "$data" ]; then
  if [ "${CI:-}" = true ]; then echo "ci-slurm-test: $data missing (required under CI)" >&2; exit 1; fi
  echo "ci-slurm-test: SKIPPED, $data not found"; exit 0
fi

work=$(mktemp -d /tmp/surfrec-slurm-test.XXXXXX)
export SLURM_CI_DIR=$work/slurm
mkdir -p "$work/frames"
cp "$data"/ParticleData_Fluid_*.bgeo "$work/frames/"
"$root/scripts/slurm/start-slurm.sh"
trap '"$root/scripts/slurm/stop-slurm.sh"' EXIT

submit() {
  "$surfrec" slurm "$root/configs/damsmall.json" --folder "$work/frames" --frames-per-task 10 --max-parallel 2 \
    --partition debug --cpus-per-task 1 --mem-per-cpu 500M --time 00:10:00 --account ci-test --submit
}
fail() { echo "ci-slurm-test: FAILED: $*" >&2; exit 1; }

echo "== first submission"
out=$(submit); echo "$out"
array=$(awk '/^array job/ {print $3}' <<<"$out"); summary=$(awk '/^summary job/ {print $3}' <<<"$out")
[ -n "$array" ] && [ -n "$summary" ] || fail "no job ids"
"$root/scripts/slurm/wait-jobs.sh" 600 "$array" "$summary" || fail "jobs did not all complete"
tasks=$(scontrol show job -o "$array" | grep -c ArrayTaskId=)
[ "$tasks" -ge 2 ] || fail "expected at least 2 array tasks, got $tasks"
meshes=$(ls "$work"/frames/*_surface_*.vtk | wc -l)
[ "$meshes" = 20 ] || fail "expected 20 meshes, found $meshes"
merged=$(ls "$work"/frames/surfrec_summary_*.json)
/usr/bin/python3 - "$merged" <<'PY' || fail "merged summary is wrong"
import json, sys
s = json.load(open(sys.argv[1]))
frames = s["frames"]
assert len(frames) == 20, len(frames)
assert all(f["status"] == "done" and f["triangles"] > 0 for f in frames), frames
print("merged summary: 20 frames done,", sum(f["triangles"] for f in frames), "triangles in all")
PY

echo "== frame 7 corrupted, resubmitted"
head -c 100000 "$data/ParticleData_Fluid_7.bgeo" > "$work/frames/ParticleData_Fluid_7.bgeo"
out=$(submit); echo "$out"
array=$(awk '/^array job/ {print $3}' <<<"$out"); summary=$(awk '/^summary job/ {print $3}' <<<"$out")
if "$root/scripts/slurm/wait-jobs.sh" 600 "$array" "$summary"; then fail "the corrupt frame went unnoticed"; fi
/usr/bin/python3 - "$work/frames" "$array" <<'PY' || fail "task summaries do not show exactly frame 7 failed"
import glob, json, sys
folder, array = sys.argv[1], sys.argv[2]
rows = []
for path in glob.glob(f"{folder}/surfrec_task_{array}_*.json"):
    rows += json.load(open(path))["frames"]
failed = sorted(r["frame"] for r in rows if r["status"] == "failed")
skipped = sum(r["status"] == "skipped" for r in rows)
assert len(rows) == 20, len(rows)
assert failed == [7], failed
assert skipped == 19, skipped
print("resubmission: frame 7 failed:", [r["message"] for r in rows if r["status"] == "failed"][0])
print("resubmission: the other 19 frames were current and skipped")
PY
echo "ci-slurm-test: passed"
