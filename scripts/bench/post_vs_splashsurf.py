#!/usr/bin/python3
"""configs/splashsurf_post.json against splashsurf 0.14's own post-processing, side by side in one run.

surfrec:    surfrec frame configs/splashsurf_post.json (mc_cleanup, feature-weighted laplacian x25,
            face normals smoothed x10)
splashsurf: --mesh-cleanup=on --mesh-smoothing-weights=on --mesh-smoothing-iters=25 --normals=on
            --normals-smoothing-iters=10
same input, r, l = 2, c, t = 0.6, threads; whole processes, the tools alternating, median of
--repeat runs; splashsurf's Python start-up (`splashsurf --startup`, median of several) subtracted
from its time and peak RSS, as in vs_splashsurf.py (whose measuring functions this reuses).
Reports triangles and the distribution of the triangles' smallest angles (1st, 5th, 50th
percentile) of both outputs.

  /usr/bin/python3 scripts/bench/post_vs_splashsurf.py [--repeat 3] [--cases dam1m,damsmall,splashsurf]
Markdown on stdout, progress on stderr, --json-out FILE for every raw measurement.
"""
import argparse
import json
import statistics
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import vs_splashsurf as vs  # noqa: E402

REPO = vs.REPO
SS_FLAGS = ["--mesh-cleanup=on", "--mesh-smoothing-weights=on", "--mesh-smoothing-iters=25", "--normals=on",
            "--normals-smoothing-iters=10"]


def read_ply_triangles(path):
    """(vertices (n,3) float64, triangles (m,3) int64) of a binary little-endian PLY with triangles."""
    with open(path, "rb") as f:
        head = b""
        while not head.endswith(b"end_header\n"):
            line = f.readline()
            if not line:
                raise ValueError(f"{path}: no PLY header")
            head += line
        text = head.decode("ascii", "replace")
        vpart = text.split("element vertex")[1].split("element face")[0]
        nv = int(vpart.split()[0])
        nf = int(text.split("element face ")[1].split()[0])
        types = {"float": "<f4", "float32": "<f4", "double": "<f8", "float64": "<f8", "uchar": "u1", "uint8": "u1",
                 "int": "<i4", "int32": "<i4", "uint": "<u4", "uint32": "<u4"}
        props = [(l.split()[2], types[l.split()[1]]) for l in vpart.splitlines() if l.startswith("property")]
        vdt = np.dtype(props)
        v = np.frombuffer(f.read(nv * vdt.itemsize), dtype=vdt, count=nv)
        face = text.split("element face")[1].splitlines()[1].split()
        fdt = np.dtype([("n", types[face[2]]), ("i", types[face[3]], 3)])
        faces = np.frombuffer(f.read(nf * fdt.itemsize), dtype=fdt, count=nf)
        if not np.all(faces["n"] == 3):
            raise ValueError(f"{path}: not all faces are triangles")
    pos = np.stack([v["x"], v["y"], v["z"]], 1).astype(np.float64)
    return pos, faces["i"].astype(np.int64)


def min_angles_deg(path):
    p, t = read_ply_triangles(path)
    a, b, c = p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]

    def angle(u, v):
        cos = np.einsum("ij,ij->i", u, v) / np.maximum(np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1), 1e-300)
        return np.degrees(np.arccos(np.clip(cos, -1, 1)))
    angles = np.stack([angle(b - a, c - a), angle(a - b, c - b), angle(a - c, b - c)], 1)
    return angles.min(axis=1)


def cases(shared, data_dir, which):
    out = []
    ss = shared / "data" / "splashsurf"
    if "dam1m" in which:
        make = shared / "peers" / "make_particles.py"
        out.append(("dam1m", vs.generate(make, data_dir / "dam1m", "dam --n 1000000 --r 0.025"), 0.025, 1.0))
    if "damsmall" in which:
        for k in (1, 6, 12, 20):
            out.append((f"damsmall{k}", shared / "data/sph/damsmall/bgeo" / f"ParticleData_Fluid_{k}.bgeo", 0.016, 1.0))
    if "splashsurf" in which:
        for f in sorted(ss.iterdir()):
            if f.suffix in (".vtk", ".bgeo"):  # splashsurf 0.14 does not read the .vtu files
                out.append((f.stem.split("_particles")[0], f, 0.025, 1.0))
    return out


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--surfrec", default=str(REPO / "build/cli/surfrec"))
    ap.add_argument("--shared", default=str(REPO.parent / "shared"))
    ap.add_argument("--data-dir", default=str(REPO / "build/bench-data"))
    ap.add_argument("--out-dir", default=str(REPO / "build/bench-post"))
    ap.add_argument("--cases", default="dam1m,damsmall,splashsurf")
    ap.add_argument("--threads", default="2")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--startup-runs", type=int, default=5)
    ap.add_argument("--json-out")
    a = ap.parse_args(argv)
    shared, out_dir = Path(a.shared), Path(a.out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    splashsurf = shared / "peers" / "splashsurf" / "splashsurf"
    config = REPO / "configs" / "splashsurf_post.json"
    startups = [vs.splashsurf_startup(splashsurf) for _ in range(a.startup_runs)]
    start_s = statistics.median(s for s, _ in startups)
    start_kb = statistics.median(k for _, k in startups)
    vs.log(f"splashsurf start-up: {start_s:.3f} s, {start_kb / 1024:.0f} MB")
    results = []
    for name, path, r, c in cases(shared, Path(a.data_dir), a.cases.split(",")):
        vs.warm_page_cache([path])
        sr_out, ss_out = out_dir / f"{name}_surfrec.ply", out_dir / f"{name}_splashsurf.ply"
        sr_cmd = [a.surfrec, "frame", config, "--input", path, "--set", f"particle_radius={r}", "--set",
                  f"cube_size={c}", "--output", sr_out, "--threads", a.threads, "-q"]
        ss_cmd = [splashsurf, "reconstruct", path, "-o", ss_out, f"-r={r}", f"-l={vs.L}", f"-c={c}", f"-t={vs.T}",
                  "-q", "-n", a.threads] + SS_FLAGS
        runs = {"surfrec": [], "splashsurf": []}
        for rep in range(a.repeat):
            vs.log(f"  {name} repetition {rep + 1}/{a.repeat}")
            for tool, cmd in (("surfrec", sr_cmd), ("splashsurf", ss_cmd)):
                m = vs.run_measured(cmd, 1800)
                if m["rc"] != 0:
                    vs.log(m["stderr"][-2000:])
                    raise SystemExit(f"{tool} failed on {name}: {m['cmd']}")
                runs[tool].append(m)
        row = {"case": name, "input": str(path), "r": r, "c": c}
        for tool, out in (("surfrec", sr_out), ("splashsurf", ss_out)):
            t = statistics.median(m["wall_s"] for m in runs[tool])
            kb = statistics.median(m["peak_rss_kb"] for m in runs[tool])
            if tool == "splashsurf":
                t, kb = t - start_s, kb - start_kb
            angles = min_angles_deg(out)
            row[tool] = {"seconds": t, "peak_rss_mb": kb / 1024, "triangles": int(len(angles)),
                         "min_angle_p1": float(np.percentile(angles, 1)), "min_angle_p5": float(np.percentile(angles, 5)),
                         "min_angle_p50": float(np.percentile(angles, 50)), "runs": runs[tool]}
        results.append(row)
    print(f"splashsurf start-up subtracted: {start_s:.3f} s, {start_kb / 1024:.0f} MB; {a.threads} threads, "
          f"median of {a.repeat}\n")
    print("| case | surfrec | splashsurf | time ratio | RSS ratio | triangles surfrec / splashsurf | "
          "min angle p1 / p5 / p50 surfrec | splashsurf |")
    print("|---|---|---|---|---|---|---|---|")
    for row in results:
        s, p = row["surfrec"], row["splashsurf"]
        print(f"| {row['case']} (c = {row['c']}) | {s['seconds']:.3f} s, {s['peak_rss_mb']:.0f} MB | "
              f"{p['seconds']:.3f} s, {p['peak_rss_mb']:.0f} MB | {s['seconds'] / p['seconds']:.2f} | "
              f"{s['peak_rss_mb'] / p['peak_rss_mb']:.2f} | {s['triangles']:,} / {p['triangles']:,} | "
              f"{s['min_angle_p1']:.1f}° / {s['min_angle_p5']:.1f}° / {s['min_angle_p50']:.1f}° | "
              f"{p['min_angle_p1']:.1f}° / {p['min_angle_p5']:.1f}° / {p['min_angle_p50']:.1f}° |")
    if a.json_out:
        Path(a.json_out).write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
