#!/usr/bin/python3
"""The anisotropic level set on a large deep frame: what the interior proof and the kept neighbour
lists change, against `sph` on the same frame.

    /usr/bin/python3 scripts/bench/anisotropic_large.py [--surfrec build/cli/surfrec] [--repeat 3] [--threads 2]

The frame is a 200 x 40 x 200 pool (1.6M particles, r = 0.01, jitter 0.1 r) from
../shared/peers/make_particles.py, written once to build/bench-data/pool40.vtk. Each
configuration runs `surfrec frame` (l = 2, c = 1, t = 0.6) --repeat times, the configurations
alternating; the table has medians of the frame's own figures (--json): total, the anisotropy stage,
the classification, the splat, peak RSS, and the blocks proven inside. The meshes of the anisotropic
configurations are compared byte for byte.
"""
import argparse
import filecmp
import json
import statistics
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_common import ensure_generated  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
SHARED = ROOT.parent / "shared"
DATA = ROOT / "build" / "bench-data"

CONFIGS = [
    ("sph", ["--set", "level_set.type=sph"]),
    ("anisotropic, skip_interior off, kept_lists_mb 64",
     ["--set", "level_set.type=anisotropic", "--set", "level_set.params.skip_interior=false",
      "--set", "level_set.params.kept_lists_mb=64"]),
    ("anisotropic, skip_interior on, kept_lists_mb 64",
     ["--set", "level_set.type=anisotropic", "--set", "level_set.params.kept_lists_mb=64"]),
    ("anisotropic, defaults (skip_interior on, kept_lists_mb 512)", ["--set", "level_set.type=anisotropic"]),
]


def run(surfrec, pool, extra, out, threads):
    cmd = [surfrec, "frame", "--input", str(pool), "--output", str(out), "--threads", str(threads), "--json",
           "--set", "particle_radius=0.01", "--set", "cube_size=1.0", "--set", "smoothing_length=2",
           "--set", "iso_value=0.6"] + extra
    text = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return json.loads(text[text.find("{"):])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--surfrec", default=str(ROOT / "build" / "cli" / "surfrec"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    pool = DATA / "pool40.vtk"
    ensure_generated(pool, ["pool", "--counts", "200,40,200", "--r", "0.01"], SHARED)
    results = {name: [] for name, _ in CONFIGS}
    for _ in range(args.repeat):
        for k, (name, extra) in enumerate(CONFIGS):
            results[name].append(run(args.surfrec, pool, extra, DATA / f"pool40_mesh{k}.ply", args.threads))
    same = all(filecmp.cmp(DATA / "pool40_mesh1.ply", DATA / f"pool40_mesh{k}.ply", shallow=False)
               for k in range(2, len(CONFIGS)))
    print("| configuration | total s | anisotropy s | classification s | splat s | peak RSS MB | proven inside / blocks |")
    print("|---|---|---|---|---|---|---|")
    for name, _ in CONFIGS:
        runs = results[name]
        med = lambda f: statistics.median(f(r) for r in runs)
        stage = lambda key: med(lambda r: r["stages"].get(key, 0.0))
        print(f"| {name} | {med(lambda r: r['seconds']):.2f} | {stage('densities and anisotropy'):.2f} | "
              f"{stage('classification'):.3f} | {stage('splat'):.2f} | {med(lambda r: r['peak_rss_bytes']) / 2**20:.0f} | "
              f"{runs[-1]['proven_inside_blocks']:,} / {runs[-1]['field_blocks']:,} |")
    print(f"\nanisotropic meshes byte-identical across the three configurations: {same}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
