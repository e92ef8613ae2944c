#!/usr/bin/env bash
# SIGINT stops a batch gracefully: exit code 130, the finished frames keep their meshes and
# sidecars, the summary is printed and written, no temporary files; a rerun does only the rest.
#   batch_interrupt_test.sh SURFREC_BINARY SCRATCH_DIR
set -uo pipefail
surfrec=$1; work=$2
source "$(dirname "$0")/fault_common.sh"
rm -rf "$work"; mkdir -p "$work"
frames=12
"$surfrec" generate --output-dir "$work" --frames $frames --radius 0.01 > /dev/null || fail "generate"
args=(--folder "$work" --threads 2 --set particle_radius=0.01 --set cube_size=0.5 --summary "$work/summary")
"$surfrec" batch "${args[@]}" > "$work/out.txt" 2>&1 &
pid=$!
for _ in $(seq 1 2400); do  # until 3 frames are done (up to 2 minutes on a busy machine)
  [[ $(find "$work" -name '*_surface_*.json' | wc -l) -ge 3 ]] && break
  sleep 0.05
done
kill -INT "$pid" 2> /dev/null
wait "$pid"; rc=$?
cat "$work/out.txt" | tail -6
[[ $rc -eq 130 ]] || fail "exit code $rc after SIGINT, expected 130"
done_count=$(find "$work" -name '*_surface_*.json' | wc -l)
[[ $done_count -ge 3 && $done_count -lt $frames ]] || fail "$done_count frames done; the interrupt came too late to test"
grep -q "^$frames frames: .*cancelled" "$work/out.txt" || fail "no summary line with the cancelled frames"
[[ -s $work/summary.json && -s $work/summary.csv ]] || fail "summary files not written"
ls "$work" | grep -q '\.tmp-' && fail "temporary files left behind"
for side in "$work"/*_surface_*.json; do
  [[ -s ${side%.json}.vtk ]] || fail "sidecar without mesh: $side"
done
reported=$(grep -cE '^\[[0-9]+/[0-9]+\] frame [0-9]+ done ' "$work/out.txt")
[[ $reported -le $done_count ]] || fail "$reported frames reported done but only $done_count sidecars"
out=$("$surfrec" batch "${args[@]}")
summary=$(grep -E "^$frames frames:" <<< "$out")
expected="$frames frames: $((frames - done_count)) done, $done_count skipped"
[[ $summary == "$expected"* ]] || fail "rerun: expected '$expected', got '$summary'"
echo "batch_interrupt_test: passed ($done_count frames kept)"
