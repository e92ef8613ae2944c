#!/usr/bin/env bash
# Disk full: surfrec writing a mesh, particles or a whole batch into a 256 KB tmpfs fails with a
# clear message and leaves no partial file.   disk_full_test.sh SURFREC_BINARY SCRATCH_DIR
# Needs root for the mount; skips without it (but not as root under CI).
set -uo pipefail
surfrec=$1; work=$2
source "$(dirname "$0")/fault_common.sh"
umount "$work/full" 2> /dev/null
rm -rf "$work"; mkdir -p "$work/in"
mount_small_tmpfs "$work/full" 256k || skip_unless_possible "cannot mount a tmpfs (needs root and mount permission)"
trap 'umount "$work/full" 2> /dev/null' EXIT

"$surfrec" generate --output-dir "$work/in" --frames 3 --radius 0.01 > /dev/null || fail "generate into a normal folder"
frame=$(ls "$work/in"/*.bgeo | head -1)

# 1. One frame: the mesh (several MB as ASCII VTK) does not fit.
out=$("$surfrec" frame -i "$frame" -o "$work/full/mesh.vtk" --set particle_radius=0.01 --set output.binary=false --quiet 2>&1)
rc=$?
echo "frame: exit $rc: $out"
[[ $rc -ne 0 ]] || fail "frame into a full disk succeeded"
grep -qi "disk is full\|no space left" <<< "$out" || fail "frame: the message does not say the disk is full"
grep -q "mesh.vtk" <<< "$out" || fail "frame: the message does not name the file"
[[ -z $(files_in "$work/full") ]] || fail "frame left files behind: $(files_in "$work/full")"

# 2. Particles (surfrec generate writes BGEO frames of about 100 KB each).
out=$("$surfrec" generate --output-dir "$work/full" --frames 20 --radius 0.005 2>&1)
rc=$?
echo "generate: exit $rc: $(tail -1 <<< "$out")"
[[ $rc -ne 0 ]] || fail "generate into a full disk succeeded"
grep -qi "disk is full\|no space left" <<< "$out" || fail "generate: the message does not say the disk is full"
ls "$work/full" | grep -q '\.tmp-' && fail "generate left temporary files"
for f in "$work"/full/*.bgeo; do  # whatever frames fitted must be complete
  [[ -e $f ]] || continue
  "$surfrec" info "$f" > /dev/null 2>&1 || fail "generate left a broken frame $(basename "$f")"
done
rm -f "$work"/full/*

# 3. A batch: every frame fails with the reason, no partial mesh, exit code 3 or 1, summary printed or a clear error.
out=$("$surfrec" batch --folder "$work/in" --output-dir "$work/full" --threads 1 --set particle_radius=0.01 \
        --set output.binary=false 2>&1)
rc=$?
echo "batch: exit $rc"; tail -4 <<< "$out"
[[ $rc -ne 0 ]] || fail "batch into a full disk succeeded"
grep -qi "disk is full\|no space left" <<< "$out" || fail "batch: the message does not say the disk is full"
ls "$work/full" | grep -q '\.tmp-' && fail "batch left temporary files: $(files_in "$work/full")"
for mesh in "$work"/full/*.vtk; do
  [[ -e $mesh ]] || continue
  [[ -e ${mesh%.vtk}.json ]] || fail "batch left a mesh without its sidecar: $(basename "$mesh")"
done
echo "disk_full_test: passed"
