#!/usr/bin/env python3
"""Re-meshing one frame in Blender (the surfrec add-on, headless) against `surfrec frame` on the
same frame with the same configuration.

    /usr/bin/python3 scripts/bench/blender_remesh.py [--surfrec build/cli/surfrec] [--module build/python]
        [--folder ../shared/data/sph/damsmall/bgeo] [--config configs/damsmall.json] [--frame 12]
        [--threads 2] [--repeat 5]

For each of two configurations (the file as it is, and the file with the `transfer_attributes`
step the add-on adds for the `velocity` attribute) it times, alternating the two (so that other
load on the machine hits both alike), best and median of --repeat runs:
- `surfrec frame CONFIG --input FRAME --output OUT.vtk --threads T`, the whole process (start,
  read, reconstruct, write);
- in one Blender session, with the add-on's cache cleared before each run,
  `bpy.ops.surfrec.reconstruct_frame()` (what the frame-change handler runs in headless Blender:
  read the particles, reconstruct, replace the surface object's mesh data), and inside it the
  part that fills the Blender mesh.
The add-on's configuration is saved and given to `surfrec frame`, so both make the same mesh.
Blender runs twice per configuration: as it starts, and with the glibc malloc tunables that
`surfrec frame` restarts itself with on Linux (transparent huge pages, 2 MB top pad, 4 MB mmap
threshold; docs/user_guide.md), given in GLIBC_TUNABLES. `surfrec frame` always runs with them.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--surfrec", default=os.path.join(ROOT, "build", "cli", "surfrec"))
    p.add_argument("--module", default=os.path.join(ROOT, "build", "python"))
    p.add_argument("--blender", default="blender")
    p.add_argument("--folder", default=os.path.join(ROOT, "..", "shared", "data", "sph", "damsmall", "bgeo"))
    p.add_argument("--config", default=os.path.join(ROOT, "configs", "damsmall.json"))
    p.add_argument("--frame", type=int, default=12)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--workdir", default="")
    return p.parse_args(argv)


# ---- inside Blender -------------------------------------------------------------------------------

def in_blender(args, transfer, result_path):
    import addon_utils
    import bpy
    os.environ["SURFREC_PYTHONPATH"] = os.path.abspath(args.module)
    sys.path.insert(0, os.path.join(ROOT, "python", "blender"))
    addon_utils.enable("surfrec_blender", default_set=True)
    addon = sys.modules["surfrec_blender"]
    scene = bpy.context.scene
    settings = scene.surfrec
    settings.config = os.path.abspath(args.config)
    settings.folder = os.path.abspath(args.folder)
    settings.threads = args.threads
    settings.transfer_attributes = transfer
    scene.frame_current = args.frame
    fill_times = []
    apply = addon.meshdata.apply

    def timed_apply(*a, **k):
        start = time.perf_counter()
        added = apply(*a, **k)
        fill_times.append(time.perf_counter() - start)
        return added

    addon.meshdata.apply = timed_apply
    config_path = result_path + ".config.json"
    addon.loader.module().Config(addon.properties.current_config(settings)).save(config_path)
    frame_path = addon.frames.path_of(settings.folder, "", args.frame)
    cli_command = [args.surfrec, "frame", config_path, "--input", frame_path,
                   "--output", result_path + ".vtk", "--threads", str(args.threads)]
    # `surfrec frame` runs with the huge-page allocator even on this small input (where it would
    # skip its restart to save memory): the reference is its fastest configuration.
    cli_env = dict(os.environ)
    cli_env.setdefault("GLIBC_TUNABLES", TUNED_MALLOC)
    totals, cli = [], []
    for _ in range(args.repeat + 1):  # the first runs (building the Reconstructor) are not counted
        start = time.perf_counter()
        subprocess.run(cli_command, check=True, stdout=subprocess.DEVNULL, env=cli_env)
        cli.append(time.perf_counter() - start)
        addon.cache.clear()
        start = time.perf_counter()
        if bpy.ops.surfrec.reconstruct_frame() != {"FINISHED"}:
            raise SystemExit("blender_remesh: " + settings.message)
        totals.append(time.perf_counter() - start)
    obj = settings.object
    with open(result_path, "w") as f:
        json.dump({"seconds": totals[1:], "fill_seconds": fill_times[1:], "cli_seconds": cli[1:],
                   "cli_command": cli_command, "vertices": len(obj.data.vertices),
                   "faces": len(obj.data.polygons), "config": config_path,
                   "attributes": sorted(a.name for a in obj.data.attributes if not a.name.startswith("."))}, f)


# ---- outside ------------------------------------------------------------------------------------

TUNED_MALLOC = "glibc.malloc.hugetlb=1:glibc.malloc.top_pad=2097152:glibc.malloc.mmap_threshold=4194304"


def blender_run(args, transfer, workdir, tuned):
    result = os.path.join(workdir, "blender_%s%s.json" % ("transfer" if transfer else "plain", "_tuned" if tuned else ""))
    command = [args.blender, "-b", "--factory-startup", "--python-exit-code", "1", "--python", os.path.abspath(__file__),
               "--", "--inside-blender", result, "--transfer" if transfer else "--no-transfer"] + sys.argv[1:]
    env = dict(os.environ, OMP_NUM_THREADS=str(args.threads))
    if tuned:
        env["GLIBC_TUNABLES"] = TUNED_MALLOC
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, env=env)
    with open(result) as f:
        return json.load(f)


def main_outside():
    args = parse_args(sys.argv[1:])
    workdir = args.workdir or tempfile.mkdtemp(prefix="surfrec_blender_bench_")
    os.makedirs(workdir, exist_ok=True)
    print("frame %d of %s, %d threads, best and median of %d" % (args.frame, args.folder, args.threads, args.repeat))
    print("| configuration | vertices | `surfrec frame` | Blender | ratio | of which filling the mesh "
          "| Blender, tuned malloc | ratio |")
    print("|---|---|---|---|---|---|---|---|")
    for transfer in (False, True):
        plain = blender_run(args, transfer, workdir, tuned=False)
        tuned = blender_run(args, transfer, workdir, tuned=True)
        name = os.path.basename(args.config) + (" + transfer_attributes" if transfer else "")
        for label, pick in (("best", min), ("median", statistics.median)):
            c, ct = pick(plain["cli_seconds"]), pick(tuned["cli_seconds"])
            b, fill, bt = pick(plain["seconds"]), pick(plain["fill_seconds"]), pick(tuned["seconds"])
            print("| %s, %s | %d | %.3f s | %.3f s | %.2fx | %.3f s | %.3f s | %.2fx |" % (
                name, label, plain["vertices"], c, b, b / c, fill, bt, bt / ct), flush=True)
        print("  cli: %s" % " ".join(plain["cli_command"]), file=sys.stderr)
        print("  blender attributes: %s" % ", ".join(plain["attributes"]), file=sys.stderr)


if "--inside-blender" in sys.argv:
    argv = sys.argv[sys.argv.index("--") + 1:]
    result_path = argv[argv.index("--inside-blender") + 1]
    transfer = "--transfer" in argv
    rest = [a for i, a in enumerate(argv) if a not in ("--inside-blender", "--transfer", "--no-transfer")
            and (i == 0 or argv[i - 1] != "--inside-blender")]
    in_blender(parse_args(rest), transfer, result_path)
elif __name__ == "__main__":
    main_outside()
