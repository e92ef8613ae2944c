#!/usr/bin/env bash
# Read-only output folder: clear error naming the folder, no file created.
#   read_only_test.sh SURFREC_BINARY SCRATCH_DIR
# Two kinds: a folder without write permission (as an unprivileged user: root ignores permissions,
# so as root the commands run as "nobody" through setpriv), and a read-only mounted file system
# (root only).
set -uo pipefail
surfrec=$1; work=$2
source "$(dirname "$0")/fault_common.sh"
umount "$work/ro_mount" 2> /dev/null
rm -rf "$work"; mkdir -p "$work/in" "$work/locked"
chmod 755 "$work"
"$surfrec" generate --output-dir "$work/in" --frames 2 --radius 0.01 > /dev/null || fail "generate into a normal folder"
chmod -R a+rX "$work/in"
frame=$(ls "$work/in"/*.bgeo | head -1)

check_refused() {  # label folder command...
  local label=$1 folder=$2; shift 2
  out=$("$@" 2>&1); rc=$?
  echo "$label: exit $rc: $(tail -1 <<< "$out")"
  [[ $rc -ne 0 ]] || fail "$label: writing into a read-only folder succeeded"
  grep -qi "read-only\|permission denied\|not writable" <<< "$out" || fail "$label: the message does not say why"
  [[ -z $(files_in "$folder") ]] || fail "$label: files were created: $(files_in "$folder")"
}

ran=0
run_as=()
if [[ $(id -u) -eq 0 ]]; then
  if command -v setpriv > /dev/null && setpriv --reuid=nobody --regid=nogroup --clear-groups true 2> /dev/null; then
    run_as=(setpriv --reuid=nobody --regid=nogroup --clear-groups)
  fi
fi
if [[ $(id -u) -ne 0 || ${#run_as[@]} -gt 0 ]]; then
  chmod 555 "$work/locked"
  # The binary must be reachable for "nobody" too.
  check_refused "frame, no write permission" "$work/locked" "${run_as[@]}" "$surfrec" frame -i "$frame" \
    -o "$work/locked/mesh.vtk" --set particle_radius=0.01 --quiet
  check_refused "batch, no write permission" "$work/locked" "${run_as[@]}" "$surfrec" batch --folder "$work/in" \
    --output-dir "$work/locked" --threads 1 --set particle_radius=0.01 --quiet
  check_refused "generate, no write permission" "$work/locked" "${run_as[@]}" "$surfrec" generate \
    --output-dir "$work/locked" --frames 1
  ran=1
fi
if mount_small_tmpfs "$work/ro_mount" 1m ro; then
  trap 'umount "$work/ro_mount" 2> /dev/null' EXIT
  check_refused "frame, read-only file system" "$work/ro_mount" "$surfrec" frame -i "$frame" \
    -o "$work/ro_mount/mesh.ply" --set particle_radius=0.01 --quiet
  check_refused "batch, read-only file system" "$work/ro_mount" "$surfrec" batch --folder "$work/in" \
    --output-dir "$work/ro_mount" --threads 1 --set particle_radius=0.01 --quiet
  ran=1
elif [[ $(id -u) -eq 0 ]]; then
  [[ ${CI:-} == true ]] && fail "cannot mount a read-only tmpfs as root under CI"
  echo "note: read-only mount not possible here; tested permissions only"
fi
[[ $ran -eq 1 ]] || skip_unless_possible "neither an unprivileged user nor a read-only mount is available"
echo "read_only_test: passed"
