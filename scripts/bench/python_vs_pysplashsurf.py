#!/usr/bin/python3
"""surfrec.reconstruct against pysplashsurf.reconstruction_pipeline, in one Python process.

    PYTHONPATH=build/python /usr/bin/python3 scripts/bench/python_vs_pysplashsurf.py [--repeat 3] [--threads 2]

Both get the same float32 (N, 3) array (read once with surfrec.read_particles) and the same
parameters (r, l = 2, c, t = 0.6, no smoothing weights); the tools alternate, best of --repeat each.
Also reported: the binding's own overhead, the Python call's wall time minus the library's
in-memory reconstruction time (Mesh.stats["seconds"], the C++ reconstruct_surface() clock).
pysplashsurf is the wheel in ../shared/peers/splashsurf, unpacked by its launcher once
(`../shared/peers/splashsurf/splashsurf --startup`); its thread pool is sized by RAYON_NUM_THREADS.
Generated inputs (dam1m) come from ../shared/peers/make_particles.py, like scripts/bench/vs_splashsurf.py.
"""
import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_common import ensure_generated  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
SHARED = ROOT.parent / "shared"
DATA = ROOT / "build" / "bench-data"


def cases():
    dam12 = SHARED / "data" / "sph" / "damsmall" / "bgeo" / "ParticleData_Fluid_12.bgeo"
    hilbert = SHARED / "data" / "splashsurf" / "hilbert_46843_particles.bgeo"  # the largest shared dataset
    return [("damsmall12", dam12, 0.016, 1.0), ("dam1m", DATA / "dam1m.vtk", 0.025, 1.0),
            ("hilbert-c0.5", hilbert, 0.025, 0.5)]


def ensure_dam1m(path):
    ensure_generated(path, ["dam", "--n", "1000000", "--r", "0.025"], SHARED)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--json", help="also write the rows to this file")
    args = ap.parse_args()
    os.environ["RAYON_NUM_THREADS"] = str(args.threads)  # before pysplashsurf starts its pool
    subprocess.run([str(SHARED / "peers" / "splashsurf" / "splashsurf"), "--startup"], check=True,
                   stdout=subprocess.DEVNULL)
    sys.path.insert(0, "/tmp/splashsurf-0.14")
    import pysplashsurf  # noqa: E402
    import surfrec  # noqa: E402

    rows = []
    print("| case | particles | surfrec.reconstruct | pysplashsurf | time ratio | binding overhead | triangles (surfrec / pysplashsurf) |")
    print("|---|---|---|---|---|---|---|")
    for name, path, r, c in cases():
        if name == "dam1m":
            ensure_dam1m(path)
        x = surfrec.read_particles(path).positions
        best_s = best_p = float("inf")
        overhead = []
        tri_s = tri_p = 0
        for _ in range(args.repeat):
            time.sleep(0.5)  # both thread pools (OpenMP's, rayon's) spin a while after work: let them idle
            t0 = time.perf_counter()
            mesh = surfrec.reconstruct(x, particle_radius=r, smoothing_length=2.0, cube_size=c, iso_value=0.6,
                                       threads=args.threads)
            t = time.perf_counter() - t0
            best_s = min(best_s, t)
            overhead.append((t - mesh.stats["seconds"]) / mesh.stats["seconds"])
            tri_s = len(mesh.triangles)
            del mesh
            time.sleep(0.5)
            t0 = time.perf_counter()
            result = pysplashsurf.reconstruction_pipeline(x, particle_radius=r, smoothing_length=2.0, cube_size=c,
                                                          iso_surface_threshold=0.6, mesh_smoothing_weights=False)
            best_p = min(best_p, time.perf_counter() - t0)
            tri_p = result[0].ncells  # (MeshWithData, SurfaceReconstruction)
            del result
        overhead.sort()
        median_overhead = overhead[len(overhead) // 2]
        row = {"case": name, "particles": len(x), "surfrec_s": best_s, "pysplashsurf_s": best_p,
               "ratio": best_s / best_p, "binding_overhead": median_overhead, "triangles": [tri_s, tri_p]}
        rows.append(row)
        print(f"| {name} | {len(x):,} | {best_s:.3f} s | {best_p:.3f} s | {best_s / best_p:.2f} | "
              f"{100 * median_overhead:.1f} % | {tri_s:,} / {tri_p:,} |", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
