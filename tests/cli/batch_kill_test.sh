#!/usr/bin/env bash
# A batch killed with SIGKILL leaves no half-written mesh, and a rerun finishes exactly the
# missing frames.   batch_kill_test.sh SURFREC_BINARY SCRATCH_DIR
set -euo pipefail
surfrec=$1; work=$2
rm -rf "$work"; mkdir -p "$work"
"$surfrec" generate --output-dir "$work" --frames 12 --radius 0.01 > /dev/null
"$surfrec" batch --folder "$work" --threads 1 --set particle_radius=0.01 --set cube_size=0.5 --quiet &
pid=$!
# Kill once a few frames are done (each frame takes a fraction of a second).
for _ in $(seq 1 2400); do  # up to 2 minutes on a busy machine
  n=$(find "$work" -name '*_surface_*.json' | wc -l)
  [ "$n" -ge 3 ] && break
  sleep 0.05
done
kill -9 "$pid" 2>/dev/null || true
wait "$pid" 2>/dev/null || true
done_before=$(find "$work" -name '*_surface_*.json' | wc -l)
echo "killed after $done_before finished frames"
[ "$done_before" -ge 1 ] && [ "$done_before" -lt 12 ] || { echo "could not kill mid-batch ($done_before done)"; exit 1; }
# Every mesh that has a sidecar is complete; a mesh without one may only be a finished write.
for side in "$work"/*_surface_*.json; do
  mesh=${side%.json}.vtk
  [ -s "$mesh" ] || { echo "sidecar without mesh: $side"; exit 1; }
done
out=$("$surfrec" batch --folder "$work" --threads 1 --set particle_radius=0.01 --set cube_size=0.5)
echo "$out" | tail -3
summary=$(echo "$out" | grep -E '^12 frames:')
expected="12 frames: $((12 - done_before)) done, $done_before skipped"
case "$summary" in
  "$expected"*) echo "rerun: $summary" ;;
  *) echo "expected '$expected', got '$summary'"; exit 1 ;;
esac
if ls "$work" | grep -q '\.tmp-'; then echo "temporary files left behind"; exit 1; fi
echo "batch_kill_test: passed"
