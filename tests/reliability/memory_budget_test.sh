#!/usr/bin/env bash
# The memory budget holds for the whole frame: the common mistakes (a particle radius 10 or 100
# times too large, smoothing_length 30, tiny cube sizes, small budgets) on a large generated frame
# (a 200 x 40 x 200 pool, 1.6 million particles), each under a hard address-space limit, end either
# in a clear error naming the parameter, quickly, or in success with the working set within the budget;
# for the isotropic and the anisotropic level set.
#   memory_budget_test.sh SURFREC_BINARY SCRATCH_DIR
set -uo pipefail
surfrec=$1; work=$2
source "$(dirname "$0")/fault_common.sh"
command -v prlimit > /dev/null || skip "prlimit (util-linux) is not installed"
# Sanitizer runtimes reserve terabytes of shadow address space: an address-space limit cannot apply.
if grep -qa -e __asan_init -e __tsan_init -e __msan_init "$surfrec"; then
  skip "$surfrec is a sanitizer build (its shadow memory needs more address space than any limit)"
fi
rm -rf "$work"; mkdir -p "$work"
frame=$work/pool.xyz
# Jittered lattice, spacing 2r with r = 0.01: raw little-endian float32 triples.
python3 - "$frame" <<'PY' || fail "could not write the pool"
import array, random, sys
r, nx, ny, nz = 0.01, 200, 40, 200
rng = random.Random(1)
out = array.array("f")
for k in range(nz):
    for j in range(ny):
        for i in range(nx):
            out.extend(((2 * i + 1) * r + rng.uniform(-0.1, 0.1) * r, (2 * j + 1) * r + rng.uniform(-0.1, 0.1) * r,
                        (2 * k + 1) * r + rng.uniform(-0.1, 0.1) * r))
if sys.byteorder != "little":
    out.byteswap()
open(sys.argv[1], "wb").write(out.tobytes())
PY
limit=$((6 * 1024 * 1024 * 1024))  # address space: virtual memory, so thread stacks and malloc arenas count

run() {  # label expect(error|either) parameter-in-message budget_mb settings...
  local label=$1 expect=$2 parameter=$3 budget=$4; shift 4
  local start end rc out seconds
  start=$(date +%s.%N)
  out=$(prlimit --as=$limit "$surfrec" frame --input "$frame" --output "$work/mesh.ply" --threads 2 --json \
        --set particle_radius=0.01 --set memory_budget_mb="$budget" "$@" 2>&1)
  rc=$?
  end=$(date +%s.%N)
  seconds=$(python3 -c "print(f'{$end - $start:.2f}')")
  if [[ $rc -ne 0 ]]; then
    echo "$label: exit $rc after $seconds s: $(grep -v '^{' <<< "$out" | tail -1)"
    grep -q -- "$parameter" <<< "$out" || fail "$label: the message does not name $parameter"
    grep -qi "out of memory\|bad_alloc\|std::" <<< "$out" && fail "$label: not a clear message"
    [[ -e $work/mesh.ply ]] && fail "$label: a mesh was written although the frame failed"
  else
    [[ $expect == either ]] || fail "$label: expected an error"
    local working
    working=$(python3 -c "import json,sys; t=sys.stdin.read(); print(json.loads(t[t.find('{'):])['working_peak_bytes'])" <<< "$out") ||
      fail "$label: no working_peak_bytes in the metrics"
    echo "$label: done after $seconds s, working set $((working / 1048576)) MB of a $budget MB budget"
    [[ $working -le $((budget * 1048576)) ]] || fail "$label: the working set exceeds the budget"
    rm -f "$work/mesh.ply" "$work/mesh.json"
  fi
}

run "radius x10" error particle_radius 2000 --set particle_radius=0.1
run "radius x100" error particle_radius 2000 --set particle_radius=1.0
run "smoothing_length 30" error smoothing_length 2000 --set smoothing_length=30
run "cube size 0.1 in 300 MB" either cube_size 300 --set cube_size=0.1
run "cube size 0.25 in 300 MB" either cube_size 300 --set cube_size=0.25
run "default parameters in 40 MB" either memory_budget_mb 40
run "default parameters in 400 MB" either memory_budget_mb 400
# The anisotropic level set holds more per particle (neighbourhoods, the surface passes' links).
run "anisotropic, radius x10" error particle_radius 2000 --set level_set.type=anisotropic --set particle_radius=0.1
run "anisotropic in 60 MB" either memory_budget_mb 60 --set level_set.type=anisotropic
run "anisotropic in 1000 MB" either memory_budget_mb 1000 --set level_set.type=anisotropic
echo "memory budget: every case failed clearly or stayed within its budget"
