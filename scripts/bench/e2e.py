#!/usr/bin/env python3
"""End-to-end benchmark: surfrec against the reference peers (vtk_recon, vdb_recon).

For each case, runs the whole `surfrec frame` process and the peers with each
thread count, repeats every run --repeat times (interleaved, so a burst of load
from other processes does not hit one tool only) and keeps the best wall time.
Wall time is measured around the child process (start-up, reading and writing
included); peak RSS is the child's maximum resident set size as reported by
/usr/bin/time -f %M (max over repeats).
Optionally compares surfrec's mesh with vtk_recon's (same r, h, cube, iso) with
meshcheck: Hausdorff distance, closedness, components, plus a direct
vertex/triangle set comparison (how many vertices coincide, how many triangles
are identical).

  scripts/bench/e2e.py --cases damsmall12,bunny-c1.0 --markdown
  scripts/bench/e2e.py --list
  scripts/bench/e2e.py                     # every case (the 1M dam takes minutes)

Binaries: surfrec from build/cli/surfrec (build: ninja -C build surfrec),
peers and meshcheck from ../peers-build beside the checkout (build: cmake -S ../shared/peers
-B ../peers-build -G Ninja -DCMAKE_BUILD_TYPE=Release && ninja -C ../peers-build).

Input formats: surfrec reads .vtk itself (older builds needed VTK for it). If
it cannot read a .vtk input, the same frame's .bgeo is
used where one exists (noted); with --xyz-fallback the .vtk positions are
converted to raw .xyz instead (noted). The peers read .vtk and raw .bin but not
.bgeo, so .bgeo inputs are converted to raw .bin for them (positions only; noted).
Conversions are cached in --out.

Results: OUT/results.json (every run: all repeats, the tools' own JSON, meshcheck
output; also kept as OUT/results-DATE-TIME.json); OUT/results.md with --markdown (also printed). Meshes: OUT/CASE/*.ply.
Exit status: 0 if every run worked (skipped runs, e.g. unreadable input, are not
failures), 1 if a run failed, 2 on usage errors or missing binaries.
Stdlib, numpy and the surfrec module (build/python, or installed) for reading particle and mesh files.
"""
import argparse
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_common import kill_on_timeout  # noqa: E402

try:
    import numpy as np
except ImportError:  # e.g. a pyenv/venv python3 first on PATH: use the system one (python3-numpy)
    if os.path.realpath(sys.executable) != os.path.realpath("/usr/bin/python3") and os.access("/usr/bin/python3", os.X_OK):
        os.execv("/usr/bin/python3", ["/usr/bin/python3", os.path.abspath(__file__)] + sys.argv[1:])
    sys.exit("e2e.py needs numpy: apt-get install python3-numpy (scripts/install-deps.sh) or pip install numpy")

REPO = Path(__file__).resolve().parents[2]
# Particle and mesh files are read through the surfrec module of the build (or an installed one).
sys.path.insert(0, str(Path(os.environ.get("SURFREC_BUILD", REPO / "build")) / "python"))
try:
    import surfrec
except ImportError:
    sys.exit("e2e.py reads files through the surfrec Python module: build it (scripts/test.sh) or install it "
             "(scripts/install-python.sh)")
DATA = Path(os.environ.get("SURFREC_SHARED_DATA", REPO.parent / "shared" / "data"))
PEERS_SRC = DATA.parent / "peers"
PEERS_BUILD_DEFAULT = REPO.parent / "peers-build"
DAMSMALL = DATA / "sph" / "damsmall"
SPLASH = DATA / "splashsurf"
MAKE_PARTICLES = PEERS_SRC / "make_particles.py"
START = time.time()
STAGES = ("read", "neighbor_search", "level_set", "extraction", "write")

BUILD_SURFREC = f"cmake -S {REPO} -B {REPO}/build -G Ninja -DCMAKE_BUILD_TYPE=Release && ninja -C {REPO}/build surfrec"
BUILD_PEERS = (f"cmake -S {PEERS_SRC} -B {PEERS_BUILD_DEFAULT} -G Ninja -DCMAKE_BUILD_TYPE=Release"
               f" && ninja -C {PEERS_BUILD_DEFAULT} -j1")


@dataclass
class Case:
    name: str
    input: Path                  # as given (.vtk, .bgeo, or generated)
    r: float                     # particle radius (absolute)
    l: float                     # smoothing length in r (h = l*r, kernel support 2h)
    c: float                     # cube size in r
    t: float                     # iso value
    bgeo: Path | None = None     # same frame as .bgeo (surfrec fallback)
    peers: tuple = ("vtk", "vdb")
    generate: str | None = None  # make_particles.py arguments (input is cached in --out)
    ref: list = field(default_factory=list)  # published figures (data README)
    about: str = ""


def _ss(fname):
    return SPLASH / fname


def make_cases():
    s = dict(r=0.025, l=2.0, t=0.6)
    cases = [
        Case("damsmall12", DAMSMALL / "vtk" / "ParticleData_Fluid_12.vtk", r=0.016, l=2.0, c=1.0, t=0.6,
             bgeo=DAMSMALL / "bgeo" / "ParticleData_Fluid_12.bgeo",
             ref=[("splashsurf 0.14", "", "0.32-0.46", 56, 86912, 173036)],
             about="sph/damsmall frame 12, 27,000 particles"),
        Case("bunny-c1.0", _ss("bunny_frame_14_7705_particles.vtk"), c=1.0, **s,
             ref=[("splashsurf 0.14", "", 0.39, 44, 18340, 36680)]),
        Case("bunny-c0.5", _ss("bunny_frame_14_7705_particles.vtk"), c=0.5, **s,
             ref=[("splashsurf 0.14", "", 0.44, 47, 73638, 147276)]),
        Case("pentagonal-c0.75", _ss("pentagonal_hexecontahedron_32286_particles.bgeo"), c=0.75, **s,
             ref=[("splashsurf 0.14", "", 1.26, 80, 285736, 571704)]),
        Case("hilbert-c0.75", _ss("hilbert_46843_particles.bgeo"), c=0.75, **s,
             ref=[("splashsurf 0.14", "", 1.17, 74, 191860, 383720)]),
        Case("hilbert-c0.5", _ss("hilbert_46843_particles.bgeo"), c=0.5, **s,
             ref=[("splashsurf 0.14", "", 1.68, 103, 433144, 866288)]),
        Case("octocat-c0.75", _ss("octocat_32614_particles.bgeo"), c=0.75, **s,
             ref=[("splashsurf 0.14", "", 0.45, 62, 84554, 169076)]),
        Case("dam_break23-c0.3", _ss("dam_break_frame_23_24389_particles.bgeo"), c=0.3, **s,
             ref=[("splashsurf 0.14", "", 1.50, 108, 505292, 1010260)]),
        Case("double_dam26-c0.3", _ss("double_dam_break_frame_26_4732_particles.vtk"), c=0.3, **s,
             ref=[("splashsurf 0.14", "", 1.09, 112, 465582, 931288)]),
        # The synthetic dam's vdb_recon run is the same in both configurations (r, cube), so it runs once,
        # in the peers' configuration.
        Case("dam1m", Path("dam1m.vtk"), r=0.025, l=2.0, c=1.0, t=0.6, peers=("vtk",),
             generate="dam --n 1000000 --r 0.025 --formats vtk",
             ref=[("splashsurf 0.14", "", 2.53, 155, None, None)],
             about="synthetic dam + spray, 1M particles, splashsurf parameters"),
        Case("dam1m-peers", Path("dam1m.vtk"), r=0.025, l=2.4, c=1.0, t=0.55, peers=("vtk", "vdb"),
             generate="dam --n 1000000 --r 0.025 --formats vtk",
             ref=[("vtk_recon", 1, 23.3, 211, None, 558000), ("vtk_recon", 2, 11.7, 211, None, 558000),
                  ("vdb_recon (2r, eroded r)", 1, 14.0, 188, None, 520000),
                  ("vdb_recon (2r, eroded r)", 2, 7.2, 188, None, 520000)],
             about="synthetic dam + spray, 1M particles, the peers' own configuration (h = 2.4r, iso 0.55)"),
    ]
    return {c.name: c for c in cases}


# ---------------------------------------------------------------------------------------------- input conversion

def read_positions(path):
    """Positions of any particle file surfrec reads (.bgeo, .vtk …), as float32 (n, 3), through the
    surfrec module."""
    return surfrec.read_particles(path).positions


def write_raw_bin(pts, path):
    """Peers' raw format: uint64 n, then n*3 float32, little endian."""
    tmp = Path(str(path) + ".tmp")
    with open(tmp, "wb") as f:
        f.write(np.uint64(len(pts)).astype("<u8").tobytes())
        f.write(pts.astype("<f4").tobytes())
    tmp.replace(path)


def write_xyz(pts, path):
    """surfrec's .xyz: float32 triples, little endian, no header."""
    tmp = Path(str(path) + ".tmp")
    tmp.write_bytes(pts.astype("<f4").tobytes())
    tmp.replace(path)


def cached_conversion(src, dst, reader, writer):
    dst = Path(dst)
    if not dst.exists() or dst.stat().st_mtime < Path(src).stat().st_mtime:
        writer(reader(src), dst)
    return dst


# ---------------------------------------------------------------------------------------------- process running

def host_busy_seconds():
    v = [int(x) for x in open("/proc/stat").readline().split()[1:9]]
    return (sum(v) - v[3] - v[4]) / os.sysconf("SC_CLK_TCK")  # all minus idle and iowait


TIME = "/usr/bin/time"


def run_measured(cmd, timeout):
    """Run cmd under /usr/bin/time; returns dict(rc, wall, rss_mb, cpu_s, foreign_cores, timed_out, stdout, stderr).

    Peak RSS comes from /usr/bin/time (%M), not from os.wait4 on our own child: Linux carries the RSS
    high-water mark across fork+exec, so a child of this (numpy-loaded) Python process would report at
    least the Python process's own RSS. /usr/bin/time forks the tool from a ~1 MB process.
    """
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err, \
            tempfile.NamedTemporaryFile("r", suffix=".time") as tf:
        busy0, t0 = host_busy_seconds(), time.perf_counter()
        p = subprocess.Popen([TIME, "-o", tf.name, "-f", "%M %U %S"] + [str(c) for c in cmd], stdout=out,
                             stderr=err, stdin=subprocess.DEVNULL, start_new_session=True)
        # A blocking wait (not Popen.wait(timeout=...), which polls in steps of up to 50 ms and
        # would round every wall time up); a timer kills the process group on a timeout.
        timer, expired = kill_on_timeout(p, timeout)
        p.wait()
        timer.cancel()
        timed_out = expired.is_set()
        wall = time.perf_counter() - t0
        busy1 = host_busy_seconds()
        out.seek(0)
        err.seek(0)
        lines = tf.read().strip().splitlines()  # "Command exited with non-zero status N" may come first
        try:
            kib, user, sys_ = lines[-1].split()
            rss_mb, cpu = int(kib) / 1024.0, float(user) + float(sys_)
        except (IndexError, ValueError):
            rss_mb, cpu = float("nan"), 0.0
        return {"rc": p.returncode, "wall": wall, "rss_mb": rss_mb, "cpu_s": cpu,
                "foreign_cores": max(0.0, (busy1 - busy0 - cpu) / wall) if wall > 0 else 0.0,
                "timed_out": timed_out,
                "stdout": out.read().decode(errors="replace"), "stderr": err.read().decode(errors="replace")}


def last_json_line(text):
    for line in reversed(text.strip().splitlines()):
        line = line.strip()
        if line.startswith("{"):
            try:
                return json.loads(line)
            except json.JSONDecodeError:
                pass
    return None


def sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


# ---------------------------------------------------------------------------------------------- mesh comparison

def read_mesh_arrays(path):
    """(vertices float64 (n,3), triangles int64 (m,3)) of a mesh file, through the surfrec module."""
    mesh = surfrec.read_mesh(path)
    return mesh.vertices.astype(np.float64), mesh.triangles.astype(np.int64)


def compare_meshes(path_a, path_b, tol):
    """Vertex-set and triangle-set agreement of two meshes (tolerance tol, absolute)."""
    va, ta = read_mesh_arrays(path_a)
    vb, tb = read_mesh_arrays(path_b)
    lo = np.minimum(va.min(0), vb.min(0)) - 2 * tol
    ka, kb = np.floor((va - lo) / tol).astype(np.int64), np.floor((vb - lo) / tol).astype(np.int64)
    dims = np.maximum(ka.max(0), kb.max(0)) + 3
    if float(np.prod(dims.astype(np.float64))) > 2.0 ** 62:
        return {"error": "coordinate range too large for the tolerance"}

    def key(k):
        return (k[:, 0] * dims[1] + k[:, 1]) * dims[2] + k[:, 2]

    order = np.argsort(key(kb), kind="stable")
    kb_sorted = key(kb)[order]
    best_d = np.full(len(va), np.inf)
    best_j = np.full(len(va), -1, dtype=np.int64)
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            for dz in (-1, 0, 1):
                q = key(ka + np.array([dx, dy, dz]))
                i = np.searchsorted(kb_sorted, q)
                # walk over equal keys (several B vertices in one cell are rare; up to 4 looked at)
                for step in range(4):
                    ii = np.minimum(i + step, len(kb_sorted) - 1)
                    hit = (i + step < len(kb_sorted)) & (kb_sorted[ii] == q)
                    if not hit.any():
                        break
                    j = order[ii]
                    d = np.linalg.norm(va - vb[j], axis=1)
                    better = hit & (d < best_d)
                    best_d[better], best_j[better] = d[better], j[better]
    matched = best_d <= tol
    res = {"tolerance": tol, "vertices_a": len(va), "vertices_b": len(vb),
           "vertices_matched": int(matched.sum()),
           "vertex_dist_max": float(best_d[matched].max()) if matched.any() else None,
           "triangles_a": len(ta), "triangles_b": len(tb)}
    mapped = np.where(matched, best_j, -1)[ta]
    ok = (mapped >= 0).all(axis=1)
    sa = np.sort(mapped[ok], axis=1)
    sb = np.sort(tb, axis=1)
    void = np.dtype((np.void, 24))
    common = np.intersect1d(np.ascontiguousarray(sa).view(void).ravel(), np.ascontiguousarray(sb).view(void).ravel())
    res["triangles_identical"] = int(len(common))
    return res


# ---------------------------------------------------------------------------------------------- benchmark

class Bench:
    def __init__(self, args, cases):
        self.a = args
        self.cases = cases
        self.out = Path(args.out)
        self.results = []        # one dict per (case, tool, threads)
        self.checks = []         # one dict per meshcheck comparison
        self.notes = {}          # case -> list of notes
        self.failed = False
        self.surfrec_sha = sha256(args.surfrec)
        self.surfrec_sha_start = self.surfrec_sha
        self.binary_changes = []

    # -- inputs
    def note(self, case, text):
        self.notes.setdefault(case.name, [])
        if text not in self.notes[case.name]:
            self.notes[case.name].append(text)
            print(f"[{case.name}] note: {text}", file=sys.stderr)

    def generated_input(self, case):
        path = self.out / case.input
        prefix = path.with_suffix("")
        if not path.exists():
            print(f"[{case.name}] generating {path} (make_particles.py {case.generate}) ...", file=sys.stderr)
            cmd = ["/usr/bin/python3", str(MAKE_PARTICLES)] + case.generate.split() + ["--out", str(prefix)]
            p = subprocess.run(cmd, capture_output=True, text=True)
            if p.returncode != 0 or not path.exists():
                raise RuntimeError(f"make_particles.py failed: {p.stderr.strip()}")
        return path

    def inputs(self, case):
        """(surfrec input, peers input) for a case; may convert and notes what it did."""
        src = self.generated_input(case) if case.generate else case.input
        if not src.exists():
            raise FileNotFoundError(f"input {src} not found")
        conv = self.out / "inputs"
        conv.mkdir(parents=True, exist_ok=True)
        peers_in = src
        if src.suffix.lower() == ".bgeo":
            peers_in = cached_conversion(src, conv / (src.stem + ".bin"), read_positions, write_raw_bin)
            self.note(case, f"peers read {peers_in.name} (raw positions converted from {src.name}; peers cannot read .bgeo)")
        return src, peers_in

    def surfrec_input(self, case, src):
        """Probe once whether surfrec reads src; fall back to .bgeo (or .xyz) for .vtk inputs."""
        if src.suffix.lower() != ".vtk":
            return src, None
        probe = self.out / case.name / "probe.ply"
        probe.parent.mkdir(parents=True, exist_ok=True)
        r = run_measured(self.surfrec_cmd(case, src, probe, 1), self.a.timeout)
        for f in (probe, probe.with_suffix(".json")):
            f.unlink(missing_ok=True)
        if r["rc"] == 0:
            return src, None
        why = r["stderr"].strip().splitlines()[-1] if r["stderr"].strip() else f"exit {r['rc']}"
        if str(src) not in why:  # not a read error of this file (bad config, crash, ...): let the runs show it
            return src, None
        if case.bgeo and case.bgeo.exists():
            self.note(case, f"surfrec read {case.bgeo.name}: it could not read the .vtk ({why})")
            return case.bgeo, None
        if self.a.xyz_fallback:
            xyz = cached_conversion(src, self.out / "inputs" / (src.stem + ".xyz"), read_positions, write_xyz)
            self.note(case, f"surfrec read {xyz.name} (positions converted from the .vtk by e2e.py): it could not "
                            f"read the .vtk ({why})")
            return xyz, None
        return None, (f"surfrec cannot read {src.suffix} and no .bgeo of this frame exists; "
                      f"pass --xyz-fallback to convert its positions. surfrec said: {why}")

    # -- commands
    def surfrec_cmd(self, case, inp, out, threads):
        cmd = [str(self.a.surfrec), "frame"]
        if self.a.config:
            cmd.append(str(self.a.config))
        cmd += ["--input", str(inp),
                "--set", f"particle_radius={case.r:g}", "--set", f"smoothing_length={case.l:g}",
                "--set", f"cube_size={case.c:g}", "--set", f"iso_value={case.t:g}",
                "--output", str(out), "--json", "--threads", str(threads)]
        return cmd

    def vtk_cmd(self, case, inp, out, threads):
        r = case.r
        return [str(self.a.peers_build / "vtk_recon"), str(inp), str(out), "--r", f"{r:.9g}",
                "--h", f"{case.l * r:.9g}", "--cube", f"{case.c * r:.9g}", "--c", f"{case.t:.9g}",
                "--threads", str(threads)]

    def vdb_cmd(self, case, inp, out, threads):
        # The closed-surface variant of the peers' README: spheres of radius 2r, true SDF eroded by r.
        r = case.r
        return [str(self.a.peers_build / "vdb_recon"), str(inp), str(out), "--r", f"{r:.9g}",
                "--radius", f"{2 * r:.9g}", "--cube", f"{case.c * r:.9g}", "--offset", f"{r:.9g}",
                "--threads", str(threads)]

    # -- running
    def binary_changed(self, case):
        """Notes (and remembers) when the surfrec binary was replaced since the last case (concurrent builds)."""
        now = sha256(self.a.surfrec)
        if now != self.surfrec_sha:
            msg = (f"the surfrec binary changed (rebuilt by someone?) before or during this case: sha256 "
                   f"{self.surfrec_sha[:12]} -> {now[:12]}; cases before and after measured different builds")
            self.note(case, msg)
            self.surfrec_sha = now
            self.binary_changes.append({"before_case": case.name, "sha256": now})

    def run_case(self, case):
        print(f"[{case.name}] r={case.r:g} l={case.l:g} c={case.c:g} t={case.t:g}", file=sys.stderr)
        self.binary_changed(case)
        try:
            src, peers_in = self.inputs(case)
        except Exception as e:  # noqa: BLE001 - report and go on with the next case
            self.failed = True
            self.results.append({"case": case.name, "tool": "(input)", "threads": None, "status": "failed",
                                 "error": str(e)})
            print(f"[{case.name}] input failed: {e}", file=sys.stderr)
            return
        cdir = self.out / case.name
        cdir.mkdir(parents=True, exist_ok=True)
        surf_in, skip_reason = self.surfrec_input(case, src)

        tools = [("surfrec", surf_in, self.surfrec_cmd)]
        if self.a.peers is not None:
            if "vtk" in case.peers and "vtk" in self.a.peers:
                tools.append(("vtk_recon", peers_in, self.vtk_cmd))
            if "vdb" in case.peers and "vdb" in self.a.peers:
                tools.append(("vdb_recon", peers_in, self.vdb_cmd))
        reference_only = set()
        if self.a.meshcheck and "vtk_recon" not in [t[0] for t in tools] and "vtk" in case.peers:
            tools.append(("vtk_recon", peers_in, self.vtk_cmd))  # needed as the meshcheck reference: run once
            reference_only.add("vtk_recon")

        recs = {}
        for tool, inp, mk in tools:
            for th in self.a.threads:
                rec = {"case": case.name, "tool": tool, "threads": th, "input": str(inp) if inp else None,
                       "case_input_suffix": src.suffix,
                       "params": {"r": case.r, "l": case.l, "c": case.c, "t": case.t},
                       "mesh": str(cdir / f"{tool}_t{th}.ply"), "runs": [], "status": "ok"}
                if tool == "surfrec" and inp is None:
                    rec.update(status="skipped", error=skip_reason)
                if tool in reference_only:
                    rec["reference_only"] = True
                rec["cmd"] = mk(case, inp, rec["mesh"], th) if inp else None
                recs[(tool, th)] = rec
                self.results.append(rec)

        for rep in range(self.a.repeat):
            for (tool, th), rec in recs.items():
                if rec["status"] != "ok" or (rep > 0 and rec.get("reference_only")):
                    continue
                r = run_measured(rec["cmd"], self.a.timeout)
                tool_json = last_json_line(r["stdout"])
                run = {k: r[k] for k in ("rc", "wall", "rss_mb", "cpu_s", "foreign_cores")}
                rec["runs"].append(run)
                if r["rc"] != 0 or tool_json is None:
                    rec.update(status="failed", error=(("timed out; " if r["timed_out"] else "") +
                                                       f"exit {r['rc']}: " + r["stderr"].strip()[-2000:]))
                    self.failed = True
                    print(f"[{case.name}] {tool} t{th} FAILED: {rec['error']}", file=sys.stderr)
                    continue
                if "best" not in rec or r["wall"] < rec["best"]["wall"]:
                    rec["best"] = dict(run, tool_json=tool_json)
                rec["rss_mb_max"] = max(rec.get("rss_mb_max", 0.0), r["rss_mb"])
                print(f"[{case.name}] {tool:9s} t{th} rep {rep + 1}/{self.a.repeat}: {r['wall']:.3f} s, "
                      f"{r['rss_mb']:.1f} MB, foreign load {r['foreign_cores']:.2f} cores", file=sys.stderr)

        for (tool, th), rec in recs.items():
            if rec["status"] == "ok":
                rec["mesh_sha256"] = sha256(rec["mesh"])
        if any(t == "surfrec" for t, _ in recs):
            self.binary_changed(case)  # replaced while this case ran?
        if tool_ok(recs, "surfrec") and len(self.a.threads) > 1:
            shas = {recs[("surfrec", th)].get("mesh_sha256") for th in self.a.threads}
            if len(shas) > 1:
                self.note(case, "surfrec's mesh differs between thread counts (not byte-identical)")
        if self.a.meshcheck:
            self.check_case(case, recs)

    def check_case(self, case, recs):
        done = {}
        for th in self.a.threads:
            s, v = recs.get(("surfrec", th)), recs.get(("vtk_recon", th))
            if not (s and v and s["status"] == "ok" and v["status"] == "ok"):
                continue
            k = (s["mesh_sha256"], v["mesh_sha256"])
            if k in done:  # byte-identical meshes: same result
                s["check"] = done[k]
                done[k]["threads"] = f"{done[k]['threads']},{th}"
                continue
            print(f"[{case.name}] meshcheck surfrec_t{th} vs vtk_recon_t{th} ...", file=sys.stderr)
            p = subprocess.run([str(self.a.peers_build / "meshcheck"), s["mesh"], v["mesh"]],
                               capture_output=True, text=True)
            mc = last_json_line(p.stdout)
            chk = {"case": case.name, "threads": th, "a": s["mesh"], "b": v["mesh"]}
            if p.returncode != 0 or mc is None:
                chk["error"] = f"meshcheck exit {p.returncode}: {p.stderr.strip()[-1000:]}"
                self.failed = True
            else:
                (self.out / case.name / f"meshcheck_t{th}.json").write_text(json.dumps(mc, indent=1) + "\n")
                chk["meshcheck"] = mc
                chk["summary"] = {
                    "hausdorff": mc["distance"]["hausdorff"], "mean_symmetric": mc["distance"]["mean_symmetric"],
                    "vertices": (mc["a"]["vertices"], mc["b"]["vertices"]),
                    "triangles": (mc["a"]["triangles"], mc["b"]["triangles"]),
                    "closed": (mc["a"]["topology"]["closed"], mc["b"]["topology"]["closed"]),
                    "components": (mc["a"]["topology"]["components"], mc["b"]["topology"]["components"]),
                    "nonmanifold_edges": (mc["a"]["topology"]["nonmanifold_edges"],
                                          mc["b"]["topology"]["nonmanifold_edges"]),
                    "boundary_edges": (mc["a"]["topology"]["boundary_edges"], mc["b"]["topology"]["boundary_edges"]),
                }
            try:
                chk["sets"] = compare_meshes(s["mesh"], v["mesh"], tol=1e-3 * case.c * case.r)
            except Exception as e:  # noqa: BLE001
                chk["sets"] = {"error": str(e)}
            self.checks.append(chk)
            s["check"] = done[k] = chk

    # -- reporting
    def markdown(self):
        L = []
        L.append(f"surfrec end-to-end benchmark, {time.strftime('%Y-%m-%d %H:%M')}, host {os.uname().nodename}, "
                 f"{os.cpu_count()} CPUs; best of {self.a.repeat} (wall = whole process; peak RSS = /usr/bin/time %M, "
                 "MB = MiB, max over repeats). `stages` = surfrec's read/neighbor_search/level_set/extraction/write "
                 "seconds of the best run. `load` = CPU cores busy with other processes during the best run. "
                 "[ref] rows are the published figures of the shared data README, not measured here.")
        L.append("")
        L.append("| case | tool | threads | wall s | peak RSS MB | vertices | triangles | surfrec stages s | "
                 "Hausdorff vs vtk_recon | notes |")
        L.append("|---|---|---|---|---|---|---|---|---|---|")
        for case in [c for c in self.cases]:
            rows = [r for r in self.results if r["case"] == case.name]
            for rec in rows:
                L.append(self.md_row(rec))
            if self.a.ref:
                for name, th, wall, rss, nv, nt in case.ref:
                    L.append(f"| {case.name} | *{name} [ref]* | {th} | *{wall}* | *{rss}* | "
                             f"{fmt_int(nv)} | {fmt_int(nt)} |  |  |  |")
        for case in self.cases:
            for n in self.notes.get(case.name, []):
                L.append(f"\n- {case.name}: {n}")
        if self.checks:
            L.append("")
            L.append("Mesh comparison, surfrec vs vtk_recon (same r, h, cube, iso). meshcheck: Hausdorff (sampled) "
                     "and mean symmetric distance, counts, closed, components (a / b). Sets: surfrec vertices with a "
                     "vtk_recon vertex within 1e-3 cube, and identical triangles (same three matched vertices).")
            L.append("")
            L.append("| case | threads | Hausdorff | mean dist | vertices (surfrec / vtk) | triangles | closed | "
                     "components | nonmanifold edges | vertices matched | max vertex dist | triangles identical |")
            L.append("|---|---|---|---|---|---|---|---|---|---|---|---|")
            for chk in self.checks:
                if "summary" not in chk:
                    L.append(f"| {chk['case']} | {chk['threads']} | {chk.get('error', '?')} |||||||||||")
                    continue
                s, st = chk["summary"], chk.get("sets", {})
                eqv = "=" if s["vertices"][0] == s["vertices"][1] else "≠"
                eqt = "=" if s["triangles"][0] == s["triangles"][1] else "≠"
                if "error" in st:
                    vm = vd = ti = st["error"]
                else:
                    vm = f"{st['vertices_matched']:,} / {st['vertices_a']:,}"
                    vd = f"{st['vertex_dist_max']:.2g}" if st["vertex_dist_max"] is not None else "-"
                    ti = f"{st['triangles_identical']:,} / {st['triangles_a']:,}"
                L.append(f"| {chk['case']} | {chk['threads']} | {s['hausdorff']:.3g} | {s['mean_symmetric']:.3g} | "
                         f"{s['vertices'][0]:,} {eqv} {s['vertices'][1]:,} | "
                         f"{s['triangles'][0]:,} {eqt} {s['triangles'][1]:,} | "
                         f"{yn(s['closed'][0])} / {yn(s['closed'][1])} | "
                         f"{s['components'][0]} / {s['components'][1]} | "
                         f"{s['nonmanifold_edges'][0]} / {s['nonmanifold_edges'][1]} | {vm} | {vd} | {ti} |")
        return "\n".join(L) + "\n"

    def md_row(self, rec):
        c, tool, th = rec["case"], rec["tool"], rec["threads"]
        if rec["status"] != "ok" or "best" not in rec:
            err = (rec.get("error") or "no successful run").replace("|", "\\|").replace("\n", " ")
            return f"| {c} | {tool} | {th if th is not None else ''} | {rec['status']} |  |  |  |  |  | {err[:300]} |"
        b, j = rec["best"], rec["best"]["tool_json"]
        nv = j.get("vertices")
        nt = j.get("triangles")
        stages = ""
        if tool == "surfrec":
            st = j.get("stages", {})
            stages = "/".join(f"{st[s]:.3f}" if s in st else "-" for s in STAGES)
        haus = ""
        chk = rec.get("check")
        if chk and "summary" in chk:
            haus = f"{chk['summary']['hausdorff']:.3g}"
        notes = []
        if rec.get("reference_only"):
            notes.append("meshcheck reference, 1 run")
        if b["foreign_cores"] >= 0.1:
            notes.append(f"load {b['foreign_cores']:.1f}")
        inp = Path(rec.get("input") or "")
        if inp.suffix != rec["case_input_suffix"]:
            notes.append(f"read {inp.suffix} (see notes)")
        return (f"| {c} | {tool} | {th} | {b['wall']:.3f} | {rec['rss_mb_max']:.1f} | {fmt_int(nv)} | "
                f"{fmt_int(nt)} | {stages} | {haus} | {', '.join(notes)} |")

    def text_summary(self):
        L = []
        for rec in self.results:
            if rec["status"] != "ok" or "best" not in rec:
                L.append(f"{rec['case']:18s} {rec['tool']:10s} t{rec['threads']}  {rec['status'].upper()}: "
                         f"{(rec.get('error') or '').splitlines()[0] if rec.get('error') else ''}")
                continue
            b, j = rec["best"], rec["best"]["tool_json"]
            chk = rec.get("check")
            h = f"  hausdorff vs vtk {chk['summary']['hausdorff']:.3g}" if chk and "summary" in chk else ""
            L.append(f"{rec['case']:18s} {rec['tool']:10s} t{rec['threads']}  {b['wall']:8.3f} s  "
                     f"{rec['rss_mb_max']:7.1f} MB  {fmt_int(j.get('vertices')):>10s} v  "
                     f"{fmt_int(j.get('triangles')):>10s} t{h}")
        return "\n".join(L) + "\n"


def tool_ok(recs, tool):
    return all(r["status"] == "ok" for (t, _), r in recs.items() if t == tool) and any(t == tool for t, _ in recs)


def fmt_int(v):
    return f"{v:,}" if isinstance(v, int) else ("—" if v is None else str(v))


def yn(b):
    return "yes" if b else "NO"


def parse_args(argv, cases):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="/tmp/surfrec-bench", help="output directory (meshes, cached inputs, results)")
    p.add_argument("--cases", default=",".join(cases),
                   help="comma-separated case names (default: all; see --list)")
    p.add_argument("--list", action="store_true", help="list the cases and exit")
    p.add_argument("--threads", default="1,2", help="comma-separated thread counts (default 1,2)")
    p.add_argument("--repeat", type=int, default=3, help="runs per measurement, best wall time kept (default 3)")
    p.add_argument("--no-peers", dest="peers_enabled", action="store_false",
                   help="run surfrec only (vtk_recon still runs if meshcheck needs it; add --no-meshcheck)")
    p.add_argument("--peers", default="vtk,vdb", help="which peers to run where a case has them (default vtk,vdb)")
    p.add_argument("--no-meshcheck", dest="meshcheck", action="store_false",
                   help="skip comparing surfrec's mesh with vtk_recon's")
    p.add_argument("--no-ref", dest="ref", action="store_false", help="leave the published [ref] rows out")
    p.add_argument("--markdown", action="store_true", help="print a Markdown table (also written to OUT/results.md)")
    p.add_argument("--xyz-fallback", action="store_true",
                   help="if surfrec cannot read a .vtk and no .bgeo of the frame exists, convert the positions "
                        "to .xyz for surfrec (noted in the results)")
    p.add_argument("--config", help="surfrec JSON config file passed before the --set overrides (default: none)")
    p.add_argument("--surfrec", default=str(REPO / "build" / "cli" / "surfrec"), help="surfrec binary")
    p.add_argument("--peers-build", default=str(PEERS_BUILD_DEFAULT), help="directory with vtk_recon, vdb_recon, meshcheck")
    p.add_argument("--timeout", type=float, default=1800, help="seconds per run before it is killed (default 1800)")
    a = p.parse_args(argv)
    a.surfrec, a.peers_build = Path(a.surfrec), Path(a.peers_build)
    try:
        a.threads = [int(x) for x in a.threads.split(",") if x.strip()]
        assert a.threads and all(t >= 1 for t in a.threads)
    except (ValueError, AssertionError):
        p.error("--threads wants a comma list of positive integers, e.g. 1,2")
    if a.repeat < 1:
        p.error("--repeat must be >= 1")
    a.case_names = [x.strip() for x in a.cases.split(",") if x.strip()]
    unknown = [n for n in a.case_names if n not in cases]
    if unknown and not a.list:
        p.error(f"unknown case(s) {', '.join(unknown)}; known: {', '.join(cases)}")
    peers = {x.strip() for x in a.peers.split(",") if x.strip()}
    if peers - {"vtk", "vdb"}:
        p.error("--peers takes vtk and/or vdb")
    a.peers = peers if a.peers_enabled else None
    return a


def check_binaries(a, cases):
    missing = []
    if not os.access(a.surfrec, os.X_OK):
        missing.append(f"surfrec binary {a.surfrec} is missing; build it with:\n    {BUILD_SURFREC}")
    else:
        build_dir = a.surfrec.parent.parent
        if shutil.which("ninja") and (build_dir / "build.ninja").exists():
            p = subprocess.run(["ninja", "-C", str(build_dir), "-n", "surfrec"], capture_output=True, text=True)
            if p.returncode == 0 and re.search(r"^\[\d+/\d+\]", p.stdout, re.M):
                print(f"warning: {a.surfrec} is out of date with its sources (ninja -C {build_dir} surfrec "
                      "would rebuild it); measuring the binary as it is", file=sys.stderr)
    need = set()
    if a.peers is not None:
        for c in cases:
            need |= {f"{x}_recon" for x in c.peers if x in a.peers}
    if a.meshcheck and any("vtk" in c.peers for c in cases):
        need |= {"vtk_recon", "meshcheck"}
    absent = [str(a.peers_build / t) for t in sorted(need) if not os.access(a.peers_build / t, os.X_OK)]
    if absent:
        missing.append(f"{', '.join(absent)} missing; build the peers (outside the repository) with:\n"
                       f"    {BUILD_PEERS}\n  or pass --peers-build DIR, or --no-peers --no-meshcheck")
    if not os.access(TIME, os.X_OK):
        missing.append(f"{TIME} is missing (used for peak RSS); install it: apt-get install time "
                       "(scripts/install-deps.sh --bench)")
    if any(c.generate for c in cases) and not MAKE_PARTICLES.exists():
        missing.append(f"{MAKE_PARTICLES} is missing (needed to generate the synthetic dam)")
    if missing:
        print("e2e.py: " + "\n".join(missing), file=sys.stderr)
        sys.exit(2)


def main(argv=None):
    all_cases = make_cases()
    a = parse_args(sys.argv[1:] if argv is None else argv, all_cases)
    if a.list:
        for c in all_cases.values():
            print(f"{c.name:18s} r={c.r:g} l={c.l:g} c={c.c:g} t={c.t:g} peers={','.join(c.peers)}  "
                  f"{c.about or c.input.name}")
        return 0
    cases = [all_cases[n] for n in a.case_names]
    check_binaries(a, cases)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    bench = Bench(a, cases)
    for c in cases:
        bench.run_case(c)

    meta = {"date": time.strftime("%Y-%m-%dT%H:%M:%S"), "host": os.uname().nodename, "cpus": os.cpu_count(),
            "argv": sys.argv, "surfrec": str(a.surfrec), "peers_build": str(a.peers_build),
            "repeat": a.repeat, "threads": a.threads, "surfrec_sha256_start": bench.surfrec_sha_start,
            "surfrec_binary_changes": bench.binary_changes}
    strip = [{k: v for k, v in r.items()} for r in bench.results]
    checks = [{k: v for k, v in c.items()} for c in bench.checks]
    blob = json.dumps({"meta": meta, "runs": strip, "meshcheck": checks, "notes": bench.notes}, indent=1,
                      default=str) + "\n"
    (out / "results.json").write_text(blob)  # the latest run; every run is also kept under its start time
    (out / f"results-{time.strftime('%Y%m%d-%H%M%S', time.localtime(START))}.json").write_text(blob)
    if a.markdown:
        md = bench.markdown()
        (out / "results.md").write_text(md)
        sys.stdout.write(md)
    else:
        sys.stdout.write(bench.text_summary())
    print(f"results: {out / 'results.json'}" + (f", {out / 'results.md'}" if a.markdown else ""), file=sys.stderr)
    return 1 if bench.failed else 0


if __name__ == "__main__":
    sys.exit(main())
