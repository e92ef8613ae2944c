#!/usr/bin/python3
"""The `anisotropic` level set against `sph` and `zhu_bridson`: flat water, thin sheets, real frames.

    PYTHONPATH=build/python /usr/bin/python3 scripts/bench/anisotropic_quality.py [--cube 0.5] [--repeat 5]

Cases (generated with ../shared/peers/make_particles.py pool, spacing 2·r_gen, jitter in r_gen):
  - pool: 60 x 12 x 60 particles, r = 0.025, jitter 0.3 r: the height spread (std) of the top face's
    vertices farther than 8 r from its edges, in r;
  - sheets: one particle thick, 40 x 1 x 40, spacing 3 r and 3.5 r (reconstructed with r = 0.025),
    jitter 0.1: closedness, components, Euler characteristic, area / (2 x footprint);
  - the damsmall frames 1, 10, 20 and the splashsurf datasets: closed and manifold, triangles, the
    level-set stage's time per stage.
Same r, l = 2, c (--cube), t = 0.6 for every level set; 2 threads. Times are the median of
--repeat reconstructions (the meshes are the same each time).
"""
import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
SHARED = ROOT.parent / "shared"
sys.path.insert(0, str(ROOT / "build" / "python"))
import surfrec  # noqa: E402

LEVEL_SETS = ["sph", "zhu_bridson", "anisotropic"]


def topology(mesh):
    """Boundary and non-manifold edges, components (edge-connected), Euler characteristic, area."""
    t = mesh.triangles.astype(np.int64)
    n = len(mesh.vertices)
    e = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    keys, counts = np.unique(e[:, 0] * n + e[:, 1], return_counts=True)
    a, b = keys // n, keys % n
    label = np.arange(n)
    while True:  # every edge hooks the root of one end under the smaller root, then full pointer jumping
        low = np.minimum(label[a], label[b])
        new = label.copy()
        np.minimum.at(new, label[a], low)
        np.minimum.at(new, label[b], low)
        while True:
            jumped = new[new]
            if np.array_equal(jumped, new):
                break
            new = jumped
        if np.array_equal(new, label):
            break
        label = new
    x = mesh.vertices.astype(np.float64)
    area = 0.5 * np.linalg.norm(np.cross(x[t[:, 1]] - x[t[:, 0]], x[t[:, 2]] - x[t[:, 0]]), axis=1).sum()
    return {"boundary": int((counts == 1).sum()), "nonmanifold": int((counts > 2).sum()),
            "components": len(np.unique(label[np.unique(t)])), "euler": n - len(keys) + len(t), "area": area}


def generate(tmp, name, counts, r_gen, jitter):
    out = Path(tmp) / name
    subprocess.run(["/usr/bin/python3", str(SHARED / "peers" / "make_particles.py"), "pool", "--counts", counts,
                    "--r", str(r_gen), "--jitter", str(jitter), "--formats", "vtk", "--out", str(out)],
                   check=True, stdout=subprocess.DEVNULL)
    return surfrec.read_particles(str(out) + ".vtk").positions


REPEAT = 1


def reconstruct(x, r, cube, level_set):
    """The mesh, and the medians of its level-set and total seconds over REPEAT runs."""
    runs = [surfrec.reconstruct(x, particle_radius=r, cube_size=cube, config={"level_set": level_set}, threads=2)
            for _ in range(REPEAT)]
    return (runs[0], float(np.median([level_set_seconds(m) for m in runs])),
            float(np.median([m.stats["seconds"] for m in runs])))


def level_set_seconds(mesh):
    skip = {"read", "write", "extraction"}
    return sum(s["seconds"] for s in mesh.stats["stage_details"] if s["name"] not in skip)


def pool(tmp, cube):
    r = 0.025
    x = generate(tmp, "pool", "60,12,60", r, 0.3)
    lo, hi = x.min(0), x.max(0)
    print("\n| pool 60x12x60, jitter 0.3 r | top-face height std | relative to sph | closed | components | level-set stages |")
    print("|---|---|---|---|---|---|")
    base = None
    for ls in LEVEL_SETS:
        m, level_set_time, _ = reconstruct(x, r, cube, ls)
        v = m.vertices
        top = (v[:, 1] > hi[1] - 2 * r) & (v[:, 0] > lo[0] + 8 * r) & (v[:, 0] < hi[0] - 8 * r) & \
              (v[:, 2] > lo[2] + 8 * r) & (v[:, 2] < hi[2] - 8 * r)
        std = float(v[top, 1].std() / r)
        base = base or std
        t = topology(m)
        print(f"| {ls} | {std:.4f} r | {std / base:.2f} | {t['boundary'] == 0 and t['nonmanifold'] == 0} | "
              f"{t['components']} | {level_set_time:.3f} s |", flush=True)


def sheets(tmp, cube):
    r = 0.025
    print("\n| sheet 40x40 | level set | closed | components | Euler | area / 2 footprint |")
    print("|---|---|---|---|---|---|")
    for spacing in (3.0, 3.5):
        x = generate(tmp, f"sheet{spacing}", "40,1,40", spacing * r / 2, 0.1)
        footprint = np.prod(x.max(0)[[0, 2]] - x.min(0)[[0, 2]] + spacing * r)
        for ls in LEVEL_SETS:
            t = topology(reconstruct(x, r, cube, ls)[0])
            print(f"| spacing {spacing} r | {ls} | {t['boundary'] == 0 and t['nonmanifold'] == 0} | {t['components']} | "
                  f"{t['euler']} | {t['area'] / (2 * footprint):.3f} |", flush=True)


def datasets(cube):
    data = SHARED / "data"
    cases = [(data / "sph" / "damsmall" / "bgeo" / f"ParticleData_Fluid_{k}.bgeo", 0.016) for k in (1, 10, 20)]
    cases += [(p, 0.025) for p in sorted((data / "splashsurf").glob("*_particles.*"))]
    print("\n| dataset | level set | closed | triangles | level-set stages | total |")
    print("|---|---|---|---|---|---|")
    for path, r in cases:
        x = surfrec.read_particles(path).positions
        for ls in ("sph", "anisotropic"):
            m, level_set_time, total = reconstruct(x, r, cube, ls)
            t = topology(m)
            print(f"| {path.name} | {ls} | {t['boundary'] == 0 and t['nonmanifold'] == 0} | {len(m.triangles):,} | "
                  f"{level_set_time:.3f} s | {total:.3f} s |", flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cube", type=float, default=0.5)
    ap.add_argument("--skip-datasets", action="store_true")
    ap.add_argument("--repeat", type=int, default=1, help="reconstructions per case; times are their median")
    a = ap.parse_args()
    global REPEAT
    REPEAT = max(1, a.repeat)
    with tempfile.TemporaryDirectory() as tmp:
        pool(tmp, a.cube)
        sheets(tmp, a.cube)
    if not a.skip_datasets:
        datasets(a.cube)


if __name__ == "__main__":
    main()
