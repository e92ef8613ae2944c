#!/usr/bin/python3
"""surfrec against splashsurf on one frame in its generator's order and shuffled.

    PYTHONPATH=build/python /usr/bin/python3 scripts/bench/input_order.py [--baseline OTHER_SURFREC] [--repeat 3]

The frame is dam1m (../shared/peers/make_particles.py dam --n 1000000 --r 0.025, as in
vs_splashsurf.py) and the same particles in a random order (a binary legacy VTK file written
beside it). For each: splashsurf 0.14 (`--normals=on`, start-up subtracted), surfrec's
`anisotropic` level set and `sph` with `"densities": "neighbor_search"` (the two paths that sum
over the neighbour search's lists), each with build/cli/surfrec and, if given, a second binary;
whole processes, r = 0.025, l = 2, c = 1, t = 0.6, 2 threads, the tools alternating, median of
--repeat. Prints a markdown table with the ratios to splashsurf.
"""
import argparse
import statistics
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import vs_splashsurf as vs  # noqa: E402
from bench_common import ensure_generated  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
SHARED = ROOT.parent / "shared"
DATA = ROOT / "build" / "bench-data"


def write_shuffled(source, target):
    """The particles of `source` in a random (seeded) order, as a binary legacy VTK file."""
    if target.exists():
        return
    import surfrec
    x = np.array(surfrec.read_particles(str(source)).positions, dtype=np.float32)
    x = x[np.random.default_rng(5).permutation(len(x))]
    partial = target.with_suffix(".partial")
    with open(partial, "wb") as f:
        f.write(b"# vtk DataFile Version 3.0\nshuffled particles\nBINARY\nDATASET POLYDATA\n")
        f.write(b"POINTS %d float\n" % len(x))
        f.write(x.astype(">f4").tobytes())
        f.write(b"\n")
    partial.replace(target)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--surfrec", default=str(ROOT / "build" / "cli" / "surfrec"))
    ap.add_argument("--baseline", help="a second surfrec binary to measure beside it")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    splashsurf = SHARED / "peers" / "splashsurf" / "splashsurf"
    ordered = DATA / "dam1m.vtk"
    ensure_generated(ordered, ["dam", "--n", "1000000", "--r", "0.025"], SHARED)
    shuffled = DATA / "dam1m_shuffled.vtk"
    write_shuffled(ordered, shuffled)

    startups = [vs.splashsurf_startup(splashsurf) for _ in range(5)]
    start_s = statistics.median(s for s, _ in startups)
    start_mb = statistics.median(kb for _, kb in startups) / 1024
    print(f"splashsurf start-up subtracted: {start_s:.3f} s, {start_mb:.0f} MB; 2 threads, median of {args.repeat}")
    common = ["--set", "particle_radius=0.025", "--set", "cube_size=1.0", "--set", "smoothing_length=2.0",
              "--set", "iso_value=0.6", "--threads", "2"]
    tools = {"splashsurf": lambda f: [splashsurf, "reconstruct", f, "-o", DATA / "order_ss.ply", "-r=0.025", "-l=2",
                                      "-c=1", "-t=0.6", "-q", "-n", "2", "--normals=on"]}
    binaries = [("", args.surfrec)] + ([(" (baseline)", args.baseline)] if args.baseline else [])
    for label, binary in binaries:
        for name, extra in (("anisotropic", ["--set", "level_set.type=anisotropic"]),
                            ("sph, densities by search", ["--set", "level_set.params.densities=neighbor_search"])):
            out = DATA / f"order_{len(tools)}.ply"
            tools[name + label] = lambda f, b=binary, e=extra, o=out: [b, "frame", "--input", f, "--output", o] + e + common

    print("| input | tool | wall s | peak RSS MB | time / splashsurf | RSS / splashsurf |")
    print("|---|---|---|---|---|---|")
    for case, path in (("dam1m", ordered), ("dam1m shuffled", shuffled)):
        runs = {t: [] for t in tools}
        for _ in range(args.repeat):
            for t, command in tools.items():
                r = vs.run_measured(command(path), 900)
                if r["rc"] != 0:
                    raise SystemExit(f"{t} failed on {path}: {r['stderr']}")
                runs[t].append(r)
        wall = {t: statistics.median(r["wall_s"] for r in rs) for t, rs in runs.items()}
        rss = {t: statistics.median(r["peak_rss_kb"] for r in rs) / 1024 for t, rs in runs.items()}
        wall["splashsurf"] -= start_s
        rss["splashsurf"] -= start_mb
        for t in tools:
            print(f"| {case} | {t} | {wall[t]:.3f} | {rss[t]:.0f} | {wall[t] / wall['splashsurf']:.2f} | "
                  f"{rss[t] / rss['splashsurf']:.2f} |", flush=True)


if __name__ == "__main__":
    main()
