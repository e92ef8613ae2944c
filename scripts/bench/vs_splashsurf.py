#!/usr/bin/python3
"""surfrec against splashsurf 0.14, side by side in one run; prints Markdown tables.

Single frames: for every case and thread count, runs the whole `surfrec frame` process and the
whole splashsurf process on the same input with the same parameters (r, l = 2.0, c, t = 0.6),
alternating the tools (surfrec, splashsurf, surfrec, ...) for --repeat repetitions, and reports
the medians. Batch (--batch): whole sequences, `surfrec batch` against splashsurf's sequence mode
with --mt-files=on and --mt-files=off.

  /usr/bin/python3 scripts/bench/vs_splashsurf.py --list
  /usr/bin/python3 scripts/bench/vs_splashsurf.py --cases damsmall12,bunny,pool25 --repeat 1
  /usr/bin/python3 scripts/bench/vs_splashsurf.py --json-out build/vs_splashsurf.json        # every case
  /usr/bin/python3 scripts/bench/vs_splashsurf.py --batch --json-out build/vs_splashsurf_batch.json
  /usr/bin/python3 scripts/bench/vs_splashsurf.py --batch --sequences damsmall --repeat 1

A case selector is a case name or the part before its last "-" (`bunny` = bunny-c1.0 and
bunny-c0.5). `--batch` alone runs only the sequences; add `--cases ...` for both.

Measurement
- Wall time: time.perf_counter() around the child process (start-up, reading and writing
  included). Peak RSS: /usr/bin/time -f %M (the child's ru_maxrss; /usr/bin/time forks it from a
  ~1 MB process, whereas a child forked from this Python process would inherit its RSS high-water
  mark through exec).
- splashsurf is the official pysplashsurf wheel run through a bash + Python wrapper, so each call
  pays the interpreter start-up and the import. `splashsurf --startup` ("SECONDS KB", itself the
  best of 5 starts) runs --startup-runs times at the beginning and once more before every case;
  the median of all is subtracted from splashsurf's median wall time and median peak RSS.
- Output: both tools write binary little-endian PLY with float positions and vertex normals
  (surfrec always writes normals; splashsurf gets --normals=on, see --ss-normals), so the files
  have the same layout and size. Vertex and triangle counts come from each PLY header.
- "floor" row per case: surfrec's own `read` + `write` stage times (its --json), median over
  all its runs of the case: the time to read the particles and write the mesh alone.
- Load: the header shows /proc/loadavg and the processes using CPU when the run starts. Before
  every case the script waits (--wait-quiet, up to 300 s) until other processes use less than
  0.15 cores; every measurement records the cores other processes used while it ran (/proc/stat
  minus the child's CPU time); one during which they used over 0.25 cores is measured again
  (--retries, default 2); the table notes rows whose kept runs still average over 0.25 cores.
- One measurement at a time; inputs are read once before each case (page cache warm).

Generated inputs (make_particles.py, legacy binary VTK, which both tools read) are written once
into --data-dir and reused (about 0.8 GB for every case and sequence, 0.4 GB of it dam10m).
Meshes go to --out-dir (overwritten by every repetition; about 1 GB with every case).
Markdown goes to stdout, progress to stderr; --json-out FILE keeps every raw measurement.
Exit status: 0 if every run worked, 1 if a run failed, 2 on usage errors or missing tools.
Standard library only (make_particles.py needs numpy, for /usr/bin/python3).
"""
import argparse
import datetime
import gzip
import hashlib
import json
import os
import platform
import re
import shlex
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_common import kill_on_timeout  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
L, T = 2.0, 0.6  # smoothing length (in r) and iso value of every case
TIME = "/usr/bin/time"
PYTHON = "/usr/bin/python3"  # make_particles.py needs numpy


def log(*a):
    print(*a, file=sys.stderr, flush=True)


def rel(p):
    """Path relative to the repository root where possible (for readable command lines)."""
    try:
        return str(Path(p).resolve().relative_to(REPO))
    except ValueError:
        return str(p)


# ------------------------------------------------------------------------------------------- cases

@dataclass
class Case:
    name: str
    input: Path        # particle file (shared data, or generated into --data-dir)
    r: float           # particle radius
    c: float           # cube size in r
    gen: str = ""      # make_particles.py arguments when the input is generated
    about: str = ""


def make_cases(shared, data_dir):
    ss = shared / "data" / "splashsurf"
    dam12 = shared / "data" / "sph" / "damsmall" / "bgeo" / "ParticleData_Fluid_12.bgeo"
    g = lambda name: data_dir / f"{name}.vtk"
    cases = [
        Case("damsmall12", dam12, 0.016, 1.0, about="SPlisHSPlasH dam break, frame 12"),
        Case("bunny-c1.0", ss / "bunny_frame_14_7705_particles.vtk", 0.025, 1.0),
        Case("bunny-c0.5", ss / "bunny_frame_14_7705_particles.vtk", 0.025, 0.5),
        Case("pentagonal-c0.75", ss / "pentagonal_hexecontahedron_32286_particles.bgeo", 0.025, 0.75),
        Case("hilbert-c0.75", ss / "hilbert_46843_particles.bgeo", 0.025, 0.75),
        Case("hilbert-c0.5", ss / "hilbert_46843_particles.bgeo", 0.025, 0.5),
        Case("octocat-c0.75", ss / "octocat_32614_particles.bgeo", 0.025, 0.75),
        Case("dam_break23-c0.3", ss / "dam_break_frame_23_24389_particles.bgeo", 0.025, 0.3),
        Case("double_dam26-c0.3", ss / "double_dam_break_frame_26_4732_particles.vtk", 0.025, 0.3),
        Case("dam1m", g("dam1m"), 0.025, 1.0, "dam --n 1000000 --r 0.025", "synthetic dam + spray"),
        Case("dam320k-c1.0", g("dam320k"), 0.0065, 1.0, "dam --n 320000 --r 0.0065"),
        Case("dam320k-c0.5", g("dam320k"), 0.0065, 0.5, "dam --n 320000 --r 0.0065"),
        Case("pool25", g("pool25"), 0.01, 1.0, "pool --counts 200,25,200 --r 0.01", "box 200x25x200"),
        Case("pool50", g("pool50"), 0.01, 1.0, "pool --counts 200,50,200 --r 0.01", "box 200x50x200"),
        Case("pool100", g("pool100"), 0.01, 1.0, "pool --counts 200,100,200 --r 0.01", "box 200x100x200"),
        # Every length scales with r (grid, kernel, spray spacing), so r only sets the coordinate
        # range: r = 0.01 keeps the 10M-particle dam within about 9 units (float32 positions).
        Case("dam10m", g("dam10m"), 0.01, 1.0, "dam --n 10000000 --r 0.01", "synthetic dam + spray, 10M"),
    ]
    return {c.name: c for c in cases}


@dataclass
class Sequence:
    name: str
    folder: Path
    pattern: str       # file name with {} for the frame number
    first: int
    last: int
    r: float
    c: float
    gen: str = ""      # make_particles.py arguments per frame, {k} = frame number


def make_sequences(shared, data_dir):
    return {s.name: s for s in [
        Sequence("damsmall", shared / "data" / "sph" / "damsmall" / "bgeo", "ParticleData_Fluid_{}.bgeo",
                 1, 20, 0.016, 1.0),
        Sequence("dam320k-seq", data_dir / "seq", "frame_{}.vtk", 1, 10, 0.0065, 1.0,
                 "dam --n 320000 --r 0.0065 --seed {k}"),
    ]}


def select(spec, table, what):
    """Names from a comma list; an item is a name or the part of names before their last '-'."""
    if spec in ("all", ""):
        return list(table)
    out = []
    for item in spec.split(","):
        item = item.strip()
        hits = [item] if item in table else [n for n in table if n.rsplit("-", 1)[0] == item]
        if not hits:
            sys.exit(f"unknown {what} '{item}'; known: {', '.join(table)}")
        out += [h for h in hits if h not in out]
    return out


# ---------------------------------------------------------------------------------- input generation

def generate(make_particles, prefix, args):
    """Write PREFIX.vtk with make_particles.py unless it exists (via a temporary prefix, then renamed)."""
    vtk = Path(str(prefix) + ".vtk")
    if vtk.exists():
        return vtk
    vtk.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(str(prefix) + ".partial")
    cmd = [PYTHON, str(make_particles)] + shlex.split(args) + ["--formats", "vtk", "--out", str(tmp)]
    log(f"  generating {rel(vtk)}: {' '.join(cmd)}")
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    Path(str(tmp) + ".json").replace(Path(str(prefix) + ".json"))  # make_particles' ground truth
    Path(str(tmp) + ".vtk").replace(vtk)
    log(f"  ... {time.perf_counter() - t0:.1f} s")
    return vtk


def warm_page_cache(paths):
    for p in paths:
        with open(p, "rb") as f:
            while f.read(1 << 22):
                pass


# ---------------------------------------------------------------------------------- process running

def host_busy_seconds():
    v = [int(x) for x in open("/proc/stat").readline().split()[1:9]]
    return (sum(v) - v[3] - v[4]) / os.sysconf("SC_CLK_TCK")  # all minus idle and iowait


def run_measured(cmd, timeout):
    """Run cmd under /usr/bin/time; dict(cmd, rc, wall_s, peak_rss_kb, cpu_s, other_cores, timed_out, stdout, stderr)."""
    cmd = [str(c) for c in cmd]
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err, \
            tempfile.NamedTemporaryFile("r", suffix=".time") as tf:
        busy0, t0 = host_busy_seconds(), time.perf_counter()
        p = subprocess.Popen([TIME, "-o", tf.name, "-f", "%M"] + cmd, stdout=out, stderr=err,
                             stdin=subprocess.DEVNULL, start_new_session=True)
        timer, expired = kill_on_timeout(p, timeout)
        # Blocking wait (no polling steps that would round the wall time up). The rusage of
        # /usr/bin/time includes its waited-for child, the tool: CPU time in microseconds (its -f %U
        # %S print 10 ms steps). Its ru_maxrss is not used (inherited from this process).
        _, status, ru = os.wait4(p.pid, 0)
        wall = time.perf_counter() - t0
        busy1 = host_busy_seconds()
        timer.cancel()
        p.returncode = os.waitstatus_to_exitcode(status)
        cpu = ru.ru_utime + ru.ru_stime
        out.seek(0)
        err.seek(0)
        lines = tf.read().strip().splitlines()  # "Command exited with non-zero status N" may come first
        try:
            rss_kb = int(lines[-1].split()[0])
        except (IndexError, ValueError):
            rss_kb = None
        return {"cmd": shlex.join(cmd), "rc": p.returncode, "wall_s": wall, "peak_rss_kb": rss_kb,
                "cpu_s": cpu, "other_cores": max(0.0, (busy1 - busy0 - cpu) / wall) if wall > 0 else 0.0,
                "timed_out": expired.is_set(),
                "stdout": out.read().decode(errors="replace")[-20000:],
                "stderr": err.read().decode(errors="replace")[-4000:]}


def last_json_line(text):
    for line in reversed(text.strip().splitlines()):
        if line.strip().startswith("{"):
            try:
                return json.loads(line)
            except json.JSONDecodeError:
                pass
    return None


def ply_counts(path):
    """(vertices, faces) from a PLY header, or (None, None)."""
    try:
        with open(path, "rb") as f:
            head = f.read(4096)
    except OSError:
        return None, None
    v = t = None
    for line in head.split(b"end_header")[0].decode("ascii", "replace").splitlines():
        w = line.split()
        if len(w) == 3 and w[0] == "element":
            if w[1] == "vertex":
                v = int(w[2])
            elif w[1] == "face":
                t = int(w[2])
    return v, t


def ply_dir_counts(folder):
    """{frame number: [vertices, faces]} of the PLY files in folder (the first number in each name,
    e.g. ParticleData_Fluid_7_surface_<hash>.ply or surf_7.ply)."""
    out = {}
    for p in sorted(Path(folder).glob("*.ply")):
        m = re.search(r"(\d+)", p.name)
        out[int(m.group(1)) if m else p.name] = list(ply_counts(p))
    return out


def splashsurf_startup(splashsurf):
    """One `splashsurf --startup`: (seconds, KB) of a Python start + pysplashsurf import."""
    out = subprocess.run([str(splashsurf), "--startup"], check=True, capture_output=True, text=True).stdout
    s, kb = out.split()[:2]
    return float(s), int(kb)


# --------------------------------------------------------------------------------------- environment

def busy_processes(interval=1.0, min_share=0.1):
    """(cores busy in all, [(name, pid, cores)] of processes over min_share of a core) during interval
    seconds, this process aside (it sleeps meanwhile)."""
    def snap():
        d = {}
        for pid in os.listdir("/proc"):
            if not pid.isdigit():
                continue
            try:
                s = open(f"/proc/{pid}/stat").read()
                name, rest = s[s.index("(") + 1:s.rindex(")")], s[s.rindex(")") + 2:].split()
                d[int(pid)] = (name, int(rest[11]) + int(rest[12]))  # utime + stime
            except (OSError, ValueError, IndexError):
                pass
        return d
    busy0, a = host_busy_seconds(), snap()
    time.sleep(interval)
    busy1, b = host_busy_seconds(), snap()
    hz = os.sysconf("SC_CLK_TCK")
    out = [(name, pid, (ticks - a[pid][1]) / hz / interval) for pid, (name, ticks) in b.items()
           if pid in a and pid != os.getpid()]
    return (busy1 - busy0) / interval, sorted([x for x in out if x[2] > min_share], key=lambda x: -x[2])


def loadavg():
    return [float(x) for x in open("/proc/loadavg").read().split()[:3]]


def file_fingerprint(path):
    """Modification time, size and hash of a file (the binary measured: it may be rebuilt meanwhile)."""
    try:
        st = os.stat(path)
        h = hashlib.sha256(Path(path).read_bytes()).hexdigest()[:12]
    except OSError:
        return {"path": str(path), "mtime": "-", "size": 0, "sha256_12": "missing"}
    return {"path": str(path), "mtime": datetime.datetime.fromtimestamp(st.st_mtime).isoformat(timespec="seconds"),
            "size": st.st_size, "sha256_12": h}


def environment(args):
    git = lambda *a: subprocess.run(["git", "-C", str(REPO)] + list(a), capture_output=True, text=True).stdout.strip()
    dirty = [l for l in git("status", "--porcelain").splitlines() if l.strip()]
    ver = subprocess.run([str(args.surfrec), "--version"], capture_output=True, text=True).stdout.strip()
    ss_ver = subprocess.run([str(args.splashsurf), "--version"], capture_output=True, text=True).stdout.strip()
    cores, busy = busy_processes()
    return {"date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
            "commit": git("rev-parse", "--short", "HEAD"), "worktree_changes": len(dirty),
            "surfrec_version": ver, "surfrec_binary": file_fingerprint(args.surfrec),
            "splashsurf": str(args.splashsurf), "splashsurf_version": ss_ver, "host": platform.node(), "cpus": os.cpu_count(),
            "loadavg_start": loadavg(), "busy_cores_start": round(cores, 2),
            "busy_processes_start": [{"name": n, "pid": p, "cores": round(c, 2)} for n, p, c in busy],
            "python": sys.version.split()[0], "argv": sys.argv}


# ----------------------------------------------------------------------------------------- commands

def surfrec_frame_cmd(args, case, out, threads):
    return [args.surfrec, "frame", args.config, "--input", case.input,
            "--set", f"particle_radius={case.r}", "--set", f"cube_size={case.c}",
            "--set", f"smoothing_length={L}", "--set", f"iso_value={T}",
            "--output", out, "--threads", threads, "--json"]


def ss_normals(args):
    return {"off": [], "on": ["--normals=on"], "sph": ["--normals=on", "--sph-normals=on"]}[args.ss_normals]


def splashsurf_frame_cmd(args, case, out, threads):
    return [args.splashsurf, "reconstruct", case.input, "-o", out, f"-r={case.r}", f"-l={L}",
            f"-c={case.c}", f"-t={T}", "-q", "-n", threads] + ss_normals(args)


def surfrec_batch_cmd(args, seq, out_dir, threads):
    return [args.surfrec, "batch", args.config, "--folder", seq.folder, "--pattern", seq.pattern,
            "--frames", f"{seq.first}:{seq.last}", "--threads", threads, "--output-dir", out_dir, "--force", "-q",
            "--set", f"particle_radius={seq.r}", "--set", f"cube_size={seq.c}",
            "--set", f"smoothing_length={L}", "--set", f"iso_value={T}", "--set", "output.format=ply"]


def splashsurf_batch_cmd(args, seq, out_dir, threads, mt_files):
    return [args.splashsurf, "reconstruct", str(seq.folder / seq.pattern), "-s", seq.first, "-e", seq.last,
            "--output-dir", out_dir, "-o", "surf_{}.ply", f"-r={seq.r}", f"-l={L}", f"-c={seq.c}", f"-t={T}",
            "-q", f"--mt-files={mt_files}", "-n", threads] + ss_normals(args)


# ---------------------------------------------------------------------------------------- measuring

class Bench:
    def __init__(self, args):
        self.args = args
        self.startup = []     # (seconds, KB) of every `splashsurf --startup`
        self.failed = False

    def probe_startup(self, n=1):
        for _ in range(n):
            self.startup.append(splashsurf_startup(self.args.splashsurf))

    def startup_median(self):
        return (statistics.median(s for s, _ in self.startup), statistics.median(k for _, k in self.startup))

    def run(self, label, cmd, mesh=None, mesh_dir=None):
        """One measurement; redone (up to --retries times, after waiting for a quiet machine) when
        other processes took more than 0.25 cores and 30 ms of CPU while it ran. The discarded
        runs stay in the raw JSON under "discarded"."""
        discarded = []
        while True:
            r = self.run_once(label, cmd, mesh, mesh_dir)
            loaded = r["other_cores"] > 0.25 and r["other_cores"] * r["wall_s"] > 0.03
            if not loaded or len(discarded) >= self.args.retries or r["rc"] != 0:
                break
            log(f"    (other processes used {r['other_cores']:.2f} cores meanwhile: measuring again)")
            r.pop("stdout", None)
            discarded.append(r)
            self.busy_check()
        r["discarded"] = discarded
        return r

    def run_once(self, label, cmd, mesh, mesh_dir):
        r = run_measured(cmd, self.args.timeout)
        r["tool"] = label
        if mesh is not None:
            r["vertices"], r["triangles"] = ply_counts(mesh) if r["rc"] == 0 else (None, None)
        if mesh_dir is not None:
            r["per_frame"] = ply_dir_counts(mesh_dir) if r["rc"] == 0 else {}
            vt = list(r["per_frame"].values())
            r["meshes"] = len(vt)
            ok = vt and all(v is not None and t is not None for v, t in vt)
            r["vertices"] = sum(v for v, _ in vt) if ok else None
            r["triangles"] = sum(t for _, t in vt) if ok else None
        ok = r["rc"] == 0 and not r["timed_out"]
        if not ok:
            self.failed = True
            log(f"    {label} FAILED (rc {r['rc']}{', timed out' if r['timed_out'] else ''}): {r['cmd']}\n"
                f"    {r['stderr'].strip()[-800:]}")
        else:
            log(f"    {label:<22} {r['wall_s']:8.3f} s {r['peak_rss_kb'] / 1024:8.1f} MB"
                f"  V {r.get('vertices')}  T {r.get('triangles')}  other load {r['other_cores']:.2f}")
        return r

    def busy_check(self):
        """Before a case: CPU use of other processes during one second (also a pause between cases);
        with --wait-quiet S, repeated until it is below 0.15 cores, for at most S seconds."""
        t0 = next_log = time.perf_counter()
        while True:
            cores, procs = busy_processes()
            now = time.perf_counter()
            if cores < 0.15 or now - t0 >= self.args.wait_quiet:
                break
            if now >= next_log:
                log(f"  waiting for a quiet machine: {cores:.2f} cores busy ("
                    + ", ".join(f"{n} {c:.1f}" for n, _, c in procs) + ")")
                next_log = now + 30
        return {"cores": round(cores, 2), "waited_s": round(time.perf_counter() - t0 - 1.0, 1),
                "processes": [{"name": n, "pid": p, "cores": round(c, 2)} for n, p, c in procs]}

    def frame_case(self, case, threads_list):
        a = self.args
        busy = self.busy_check()
        warm_page_cache([case.input])
        self.probe_startup()
        out = a.out_dir / case.name
        out.mkdir(parents=True, exist_ok=True)
        res = {"case": case.name, "input": str(case.input), "r": case.r, "l": L, "c": case.c, "t": T,
               "generated_with": case.gen, "input_bytes": case.input.stat().st_size, "busy_before": busy,
               "surfrec_binary": [file_fingerprint(a.surfrec)], "runs": {}}
        for n in threads_list:
            runs = {"surfrec": [], "splashsurf": []}
            for rep in range(a.repeat):
                log(f"  {case.name}, {n} thread(s), repetition {rep + 1}/{a.repeat}")
                s_out, p_out = out / f"surfrec_t{n}.ply", out / f"splashsurf_t{n}.ply"
                r = self.run("surfrec", surfrec_frame_cmd(a, case, s_out, n), mesh=s_out)
                r["json"] = last_json_line(r["stdout"])
                r["stdout"] = r["stdout"][-2000:] if r["json"] is None else ""
                runs["surfrec"].append(r)
                runs["splashsurf"].append(self.run("splashsurf", splashsurf_frame_cmd(a, case, p_out, n), mesh=p_out))
            res["runs"][str(n)] = runs
        res["surfrec_binary"].append(file_fingerprint(a.surfrec))  # a rebuild meanwhile would show here
        return res

    def sequence(self, seq, threads_list):
        a = self.args
        files = [seq.folder / seq.pattern.format(k) for k in range(seq.first, seq.last + 1)]
        busy = self.busy_check()
        warm_page_cache(files)
        self.probe_startup()
        res = {"sequence": seq.name, "folder": str(seq.folder), "pattern": seq.pattern, "frames": len(files),
               "busy_before": busy, "surfrec_binary": [file_fingerprint(a.surfrec)],
               "r": seq.r, "l": L, "c": seq.c, "t": T, "generated_with": seq.gen,
               "input_bytes": sum(f.stat().st_size for f in files), "runs": {}}
        for n in threads_list:
            runs = {"surfrec": [], "splashsurf_mt_on": [], "splashsurf_mt_off": []}
            for rep in range(a.repeat):
                log(f"  {seq.name}, {n} thread(s), repetition {rep + 1}/{a.repeat}")
                base = a.out_dir / f"batch-{seq.name}" / f"t{n}"
                for tool in runs:
                    d = base / tool
                    d.mkdir(parents=True, exist_ok=True)
                    for old in d.glob("*.ply"):
                        old.unlink()  # so the counts below are this run's meshes
                    cmd = (surfrec_batch_cmd(a, seq, d, n) if tool == "surfrec" else
                           splashsurf_batch_cmd(a, seq, d, n, "on" if tool.endswith("on") else "off"))
                    runs[tool].append(self.run(tool, cmd, mesh_dir=d))
            res["runs"][str(n)] = runs
        res["surfrec_binary"].append(file_fingerprint(a.surfrec))  # a rebuild meanwhile would show here
        return res


# ------------------------------------------------------------------------------------------ summary

def other_load(runs):
    """CPU cores used by other processes, averaged over the runs' wall time (jiffy noise averages out)."""
    w = sum(r["wall_s"] for r in runs)
    return sum(r["other_cores"] * r["wall_s"] for r in runs) / w if w > 0 else 0.0


def med(runs, key):
    v = [r[key] for r in runs if r["rc"] == 0 and not r["timed_out"] and r.get(key) is not None]
    return statistics.median(v) if v else None


def stage_names(runs):
    """surfrec's stage names in pipeline order (its --json stage_details), from the first run that has them."""
    for r in runs:
        js = r.get("json") or {}
        if js.get("stage_details"):
            return [d["name"] for d in js["stage_details"]]
        if js.get("stages"):
            return list(js["stages"])
    return []


def med_stage(runs, stage):
    v = [r["json"]["stages"][stage] for r in runs
         if r["rc"] == 0 and r.get("json") and stage in r["json"].get("stages", {})]
    return statistics.median(v) if v else None


def counts(runs):
    ok = [r for r in runs if r["rc"] == 0 and not r["timed_out"]]
    if not ok:
        return None
    vt = {(r.get("vertices"), r.get("triangles")) for r in ok}
    return sorted(vt, key=str)[0] if len(vt) == 1 else "varies"


def fmt(x, digits=3):
    return "—" if x is None else f"{x:.{digits}f}"


def fmt_int(n):
    return "—" if n is None else f"{n:,}"


def fmt_vt(vt):
    if vt is None:
        return "—"
    if vt == "varies":
        return "varies"
    v, t = vt
    return "—" if v is None else f"{v:,} / {t:,}"


def summarize_frame(res, startup):
    """One row per thread count, plus the floor row."""
    s0, kb0 = startup
    rows, floor_runs = [], []
    for n, runs in res["runs"].items():
        su, ss = runs["surfrec"], runs["splashsurf"]
        floor_runs += su
        sw, skb = med(su, "wall_s"), med(su, "peak_rss_kb")
        pw, pkb = med(ss, "wall_s"), med(ss, "peak_rss_kb")
        pw_net = None if pw is None else pw - s0
        pkb_net = None if pkb is None else pkb - kb0
        js = next((r["json"] for r in su if r.get("json")), None) or {}
        row = {"threads": int(n), "particles": js.get("particles"),
               "surfrec_wall_s": sw, "surfrec_peak_mb": None if skb is None else skb / 1024,
               "splashsurf_wall_s_raw": pw, "splashsurf_peak_mb_raw": None if pkb is None else pkb / 1024,
               "splashsurf_wall_s": pw_net, "splashsurf_peak_mb": None if pkb_net is None else pkb_net / 1024,
               "time_ratio": sw / pw_net if sw and pw_net and pw_net > 0 else None,
               "rss_ratio": skb / pkb_net if skb and pkb_net and pkb_net > 0 else None,
               "surfrec_vt": counts(su), "splashsurf_vt": counts(ss),
               "stages": {st: med_stage(su, st) for st in stage_names(su)},
               "other_cores": other_load(su + ss),
               "failures": sum(1 for r in su + ss if r["rc"] != 0 or r["timed_out"]),
               "remeasured": sum(len(r.get("discarded", [])) for r in su + ss)}
        rows.append(row)
    rd, wr = med_stage(floor_runs, "read"), med_stage(floor_runs, "write")
    floor = {"read_s": rd, "write_s": wr, "floor_s": None if rd is None or wr is None else rd + wr}
    return rows, floor


def summarize_sequence(res, startup):
    s0, kb0 = startup
    rows = []
    for n, runs in res["runs"].items():
        everything = [r for rr in runs.values() for r in rr]
        row = {"threads": int(n), "other_cores": other_load(everything), "failures": 0,
               "remeasured": sum(len(r.get("discarded", [])) for r in everything)}
        for tool, rr in runs.items():
            w, kb = med(rr, "wall_s"), med(rr, "peak_rss_kb")
            if tool != "surfrec":
                w = None if w is None else w - s0
                kb = None if kb is None else kb - kb0
            last = next((r for r in reversed(rr) if r["rc"] == 0), {})
            row[tool] = {"wall_s": w, "peak_mb": None if kb is None else kb / 1024, "vt": counts(rr),
                         "meshes": last.get("meshes", 0), "per_frame": last.get("per_frame", {})}
            row["failures"] += sum(1 for r in rr if r["rc"] != 0 or r["timed_out"])
        ss = [t for t in ("splashsurf_mt_on", "splashsurf_mt_off") if row[t]["wall_s"] is not None]
        best = min(ss, key=lambda t: row[t]["wall_s"]) if ss else None
        su = row["surfrec"]
        row["faster_splashsurf"] = best
        row["time_ratio"] = (su["wall_s"] / row[best]["wall_s"]
                             if best and su["wall_s"] and row[best]["wall_s"] > 0 else None)
        row["rss_ratio"] = (su["peak_mb"] / row[best]["peak_mb"]
                            if best and su["peak_mb"] and row[best]["peak_mb"] > 0 else None)
        rows.append(row)
    return rows


def notes_for(row, res, extra=()):
    notes = list(extra)
    if row.get("failures"):
        notes.append(f"{row['failures']} run(s) failed")
    if row.get("remeasured"):
        notes.append(f"{row['remeasured']} run(s) redone (other load)")
    if row.get("other_cores", 0) > 0.25:
        notes.append(f"other load {row['other_cores']:.1f} cores")
    busy = res.get("busy_before", {})
    if busy.get("cores", 0) >= 0.15 and row is res["rows"][0]:
        notes.append(f"{busy['cores']:.1f} cores busy before the case ("
                     + ", ".join(f"{b['name']} {b['cores']:.1f}" for b in busy["processes"]) + ")")
    return "; ".join(notes)


def markdown_header(env, startup, args):
    s0, kb0 = startup
    busy = ", ".join(f"{b['name']} {b['cores']:.2f}" for b in env["busy_processes_start"]) or "none over 0.1 core"
    b = env["surfrec_binary"]
    lines = [
        f"surfrec vs {env['splashsurf_version'] or 'splashsurf'} — {env['date']}, commit {env['commit']}"
        + (f" (+{env['worktree_changes']} uncommitted changes in the worktree)" if env["worktree_changes"] else "")
        + f", {env['surfrec_version']}, binary {rel(b['path'])} built {b['mtime']} (sha256 {b['sha256_12']})",
        "",
        f"Host {env['host']}, {env['cpus']} CPUs; load average at start {env['loadavg_start'][0]:.2f} (1 min), "
        f"{env['loadavg_start'][1]:.2f} (5 min); other processes at start: {env['busy_cores_start']:.2f} cores busy ({busy}).",
        f"Median of {args.repeat} run(s) per tool, tools alternated; r as given, l = {L}, t = {T}; "
        f"splashsurf {'--normals=on' if args.ss_normals != 'off' else 'without normals'}"
        f"{' --sph-normals=on' if args.ss_normals == 'sph' else ''}, both write binary PLY. "
        f"splashsurf start-up subtracted: {s0:.3f} s, {kb0 / 1024:.1f} MB (median of {len(args.bench.startup)} "
        f"`splashsurf --startup`). MB = MiB of peak RSS (whole process). "
        "Ratios are surfrec / splashsurf (below 1: surfrec faster or smaller).",
        "",
    ]
    return lines


def markdown_frames(results):
    # The stage names come from surfrec's --json (they change with the pipeline); one legend in
    # the column title when every row has the same stages, otherwise names in every row.
    seqs = {tuple(row["stages"]) for res in results for row in res["rows"] if row["stages"]}
    legend = "/".join(next(iter(seqs))) if len(seqs) == 1 else "name=s"
    lines = ["| case | particles | threads | surfrec wall s | surfrec peak MB | splashsurf wall s | "
             "splashsurf peak MB | time ratio | RSS ratio | surfrec V / T | splashsurf V / T | "
             f"surfrec stages s ({legend}) | notes |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for res in results:
        for row in res["rows"]:
            extra = []
            a_, b_ = row["surfrec_vt"], row["splashsurf_vt"]
            if isinstance(a_, tuple) and isinstance(b_, tuple) and None not in a_ + b_ and a_ != b_:
                extra.append(f"splashsurf {b_[0] - a_[0]:+d} V, {b_[1] - a_[1]:+d} T")
            elif a_ == "varies" or b_ == "varies":
                extra.append("counts vary between runs")
            st = ("/".join(fmt(v) for v in row["stages"].values()) if len(seqs) == 1 else
                  " ".join(f"{k}={fmt(v)}" for k, v in row["stages"].items()))
            lines.append(
                f"| {res['case']} | {fmt_int(row['particles'])} | {row['threads']} | {fmt(row['surfrec_wall_s'])} | "
                f"{fmt(row['surfrec_peak_mb'], 1)} | {fmt(row['splashsurf_wall_s'])} | "
                f"{fmt(row['splashsurf_peak_mb'], 1)} | {fmt(row['time_ratio'], 2)} | {fmt(row['rss_ratio'], 2)} | "
                f"{fmt_vt(row['surfrec_vt'])} | {fmt_vt(row['splashsurf_vt'])} | {st} | {notes_for(row, res, extra)} |")
        f = res["floor"]
        lines.append(f"| {res['case']} | floor | — | {fmt(f['floor_s'])} |  |  |  |  |  |  |  | "
                     f"read {fmt(f['read_s'])} + write {fmt(f['write_s'])} | surfrec's read + write stages |")
    lines.append("")
    lines.append("splashsurf columns: start-up subtracted. floor: surfrec's `read` + `write` stage times "
                 "(median over all its runs of the case), the time to read the particles and write the mesh alone.")
    lines.append("")
    return lines


def markdown_sequences(results):
    lines = ["| sequence | frames | particles/frame | threads | surfrec batch wall s | surfrec peak MB | "
             "splashsurf mt-files=on wall s | peak MB | splashsurf mt-files=off wall s | peak MB | "
             "time ratio (vs faster) | RSS ratio (vs faster) | surfrec V / T (all frames) | splashsurf V / T (all frames) | notes |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for res in results:
        for row in res["rows"]:
            su, on, off = row["surfrec"], row["splashsurf_mt_on"], row["splashsurf_mt_off"]
            best = row["faster_splashsurf"]
            extra = []
            if best:
                extra.append(f"faster splashsurf: mt-files={'on' if best.endswith('on') else 'off'}")
                a_, b_ = su["per_frame"], row[best]["per_frame"]
                diff = [f"{k} ({b_[k][0] - a_[k][0]:+d} V, {b_[k][1] - a_[k][1]:+d} T)" for k in sorted(a_, key=str)
                        if k in b_ and None not in a_[k] + b_[k] and a_[k] != b_[k]]
                if diff:
                    extra.append("splashsurf's counts differ in frame " + ", ".join(diff))
            for t, lab in ((su, "surfrec"), (on, "mt on"), (off, "mt off")):
                if t["meshes"] != res["frames"]:
                    extra.append(f"{lab}: {t['meshes']} meshes")
            lines.append(
                f"| {res['sequence']} | {res['frames']} | {fmt_int(res.get('particles_per_frame'))} | {row['threads']} | "
                f"{fmt(su['wall_s'])} | {fmt(su['peak_mb'], 1)} | {fmt(on['wall_s'])} | {fmt(on['peak_mb'], 1)} | "
                f"{fmt(off['wall_s'])} | {fmt(off['peak_mb'], 1)} | {fmt(row['time_ratio'], 2)} | "
                f"{fmt(row['rss_ratio'], 2)} | {fmt_vt(su['vt'])} | {fmt_vt(row[best]['vt'] if best else None)} | "
                f"{notes_for(row, res, extra)} |")
    lines.append("")
    lines.append("Whole processes (every frame read and written; surfrec also writes a JSON sidecar per frame and "
                 "a summary .json/.csv). splashsurf columns: start-up subtracted once per process.")
    lines.append("")
    return lines


def particles_in_vtk_or_bgeo(path):
    """Particle count from a legacy VTK header (POINTS n) or a gzip/plain BGEO header, else None."""
    with open(path, "rb") as f:
        head = f.read(2)
    try:
        if head == b"\x1f\x8b":
            with gzip.open(path, "rb") as f:
                b = f.read(64)
        else:
            with open(path, "rb") as f:
                b = f.read(4096)
        if b[:4] == b"Bgeo":
            return int.from_bytes(b[9:13], "big")  # "Bgeo" "V" version(4) n_points(4)
        m = re.search(rb"\nPOINTS\s+(\d+)", b)
        return int(m.group(1)) if m else None
    except (OSError, ValueError):
        return None


# ------------------------------------------------------------------------------------------------ main

def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", help="comma list of cases (default: all, unless --batch); see --list")
    ap.add_argument("--batch", action="store_true", help="measure whole sequences (surfrec batch vs splashsurf -s/-e)")
    ap.add_argument("--sequences", default="all", help="with --batch: comma list (damsmall, dam320k-seq)")
    ap.add_argument("--threads", default="1,2", help="thread counts (surfrec --threads N, splashsurf -n N)")
    ap.add_argument("--repeat", type=int, default=3, help="runs per tool and thread count (median reported)")
    ap.add_argument("--startup-runs", type=int, default=3,
                    help="`splashsurf --startup` calls at the beginning (plus one before every case)")
    ap.add_argument("--ss-normals", choices=("on", "off", "sph"), default="on",
                    help="splashsurf normals: on (--normals=on, area weighted, default), off, sph (--sph-normals=on)")
    ap.add_argument("--shared", type=Path, default=REPO.parent / "shared", help="shared folder (data, peers)")
    ap.add_argument("--splashsurf", type=Path, help="splashsurf CLI (default: SHARED/peers/splashsurf/splashsurf)")
    ap.add_argument("--surfrec", type=Path, default=REPO / "build" / "cli" / "surfrec")
    ap.add_argument("--config", type=Path, default=REPO / "configs" / "default.json")
    ap.add_argument("--data-dir", type=Path, default=REPO / "build" / "bench-data", help="generated inputs (reused)")
    ap.add_argument("--out-dir", type=Path, default=REPO / "build" / "bench-vs-splashsurf", help="meshes")
    ap.add_argument("--json-out", type=Path, help="write every raw measurement here")
    ap.add_argument("--wait-quiet", type=float, default=300.0,
                    help="before each case, wait up to this many seconds until other processes use < 0.15 cores")
    ap.add_argument("--retries", type=int, default=2,
                    help="measure again (at most this many times) when other processes used > 0.25 cores meanwhile")
    ap.add_argument("--timeout", type=float, default=1800.0, help="seconds per process")
    ap.add_argument("--list", action="store_true", help="list cases and sequences and exit")
    a = ap.parse_args(argv)
    a.shared = a.shared.resolve()
    a.splashsurf = (a.splashsurf or a.shared / "peers" / "splashsurf" / "splashsurf").resolve()
    a.data_dir, a.out_dir = a.data_dir.resolve(), a.out_dir.resolve()
    a.surfrec, a.config = a.surfrec.resolve(), a.config.resolve()
    a.threads_list = [int(x) for x in a.threads.split(",")]
    return a


def main(argv):
    a = parse_args(argv)
    cases = make_cases(a.shared, a.data_dir)
    seqs = make_sequences(a.shared, a.data_dir)
    if a.list:
        for c in cases.values():
            print(f"{c.name:<18} r={c.r} c={c.c}  {rel(c.input)}  {('generated: ' + c.gen) if c.gen else ''}"
                  f"{'  (' + c.about + ')' if c.about else ''}")
        for s in seqs.values():
            print(f"{s.name:<18} r={s.r} c={s.c}  {rel(s.folder / s.pattern)} frames {s.first}..{s.last}"
                  f"  {('generated: ' + s.gen) if s.gen else ''}")
        return 0
    for tool in (a.surfrec, a.splashsurf, Path(TIME), Path(PYTHON)):
        if not os.access(tool, os.X_OK):
            log(f"missing executable: {tool}")
            return 2
    make_particles = a.shared / "peers" / "make_particles.py"
    case_names = select(a.cases, cases, "case") if (a.cases or not a.batch) else []
    seq_names = select(a.sequences, seqs, "sequence") if a.batch else []

    # Inputs first (generation is not measured and must not overlap a measurement).
    for name in case_names:
        c = cases[name]
        if c.gen:
            generate(make_particles, c.input.with_suffix(""), c.gen)
        if not c.input.exists():
            log(f"missing input {c.input}")
            return 2
    for name in seq_names:
        s = seqs[name]
        for k in range(s.first, s.last + 1):
            if s.gen:
                generate(make_particles, s.folder / s.pattern.format(k).rsplit(".", 1)[0], s.gen.format(k=k))
            if not (s.folder / s.pattern.format(k)).exists():
                log(f"missing input {s.folder / s.pattern.format(k)}")
                return 2

    env = environment(a)
    log(f"commit {env['commit']}, load average {env['loadavg_start']}, busy: {env['busy_processes_start']}")
    bench = a.bench = Bench(a)
    bench.busy_check()
    bench.probe_startup(a.startup_runs)

    frame_results, seq_results = [], []
    options = {"threads": a.threads_list, "repeat": a.repeat, "ss_normals": a.ss_normals,
               "config": str(a.config), "l": L, "t": T}

    def save_json():  # after every case too, so an interrupted run keeps what it measured
        if a.json_out:
            a.json_out.parent.mkdir(parents=True, exist_ok=True)
            startup = bench.startup_median()
            doc = {"environment": env, "splashsurf_startup": [{"seconds": s, "kb": k} for s, k in bench.startup],
                   "splashsurf_startup_median": {"seconds": startup[0], "kb": startup[1]},
                   "options": options, "cases": frame_results, "sequences": seq_results}
            tmp = a.json_out.with_name(a.json_out.name + ".tmp")
            tmp.write_text(json.dumps(doc, indent=1, default=str) + "\n")
            tmp.replace(a.json_out)

    t_start = time.perf_counter()
    for name in case_names:
        log(f"case {name}")
        frame_results.append(bench.frame_case(cases[name], a.threads_list))
        save_json()
    for name in seq_names:
        log(f"sequence {name}")
        res = bench.sequence(seqs[name], a.threads_list)
        s = seqs[name]
        res["particles_per_frame"] = particles_in_vtk_or_bgeo(s.folder / s.pattern.format(s.first))
        seq_results.append(res)
        save_json()

    startup = bench.startup_median()
    for res in frame_results:
        res["rows"], res["floor"] = summarize_frame(res, startup)
    for res in seq_results:
        res["rows"] = summarize_sequence(res, startup)
    env["loadavg_end"] = loadavg()
    env["minutes"] = (time.perf_counter() - t_start) / 60
    # The binary measured: fingerprints at the start and end of every case (a rebuild in between
    # would mix two builds).
    used = {}
    for res in frame_results + seq_results:
        for fp in res["surfrec_binary"]:
            used.setdefault(fp["sha256_12"], (fp, []))[1].append(res.get("case") or res.get("sequence"))
    if len(used) == 1:
        env["surfrec_binary"] = next(iter(used.values()))[0]
    elif len(used) > 1:
        env["warning"] = ("the surfrec binary changed during the run, the figures mix builds: " + "; ".join(
            f"sha256 {h} (built {fp['mtime']}): {', '.join(dict.fromkeys(names))}" for h, (fp, names) in used.items()))

    md = markdown_header(env, startup, a)
    if env.get("warning"):
        md += [f"**Warning: {env['warning']}; the figures mix two builds.**", ""]
    if frame_results:
        md += markdown_frames(frame_results)
    if seq_results:
        md += markdown_sequences(seq_results)
    md.append(f"Run took {env['minutes']:.1f} min; load average at the end {env['loadavg_end'][0]:.2f}.")
    print("\n".join(md))

    if a.json_out:
        save_json()
        log(f"raw measurements: {a.json_out}")
    return 1 if bench.failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
