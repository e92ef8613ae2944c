#!/usr/bin/env python3
"""Re-meshing one frame in Blender (the surfrec add-on, headless) against `surfrec frame` on the
same frame with the same configuration.

    /usr/bin/python3 scripts/bench/blender_remesh.py [--surfrec build/cli/surfrec] [--module build/python]
        [--folder ../shared/data/sph/damsmall/bgeo] [--config configs/damsmall.json] [--frame 12]
        [--threads 2] [--repeat 5]

For each of two configurations (the file as it is, and the file with the `transfer_attributes`
step the add-on adds for the `velocity` attribute) it times, median of --repeat runs:
- `surfrec frame CONFIG --input FRAME --output OUT.vtk --threads T`, the whole process (start,
  read, reconstruct, write);
- in one Blender session, with the add-on's cache cleared before each run,
  `bpy.ops.surfrec.reconstruct_frame()` (what the frame-change handler runs in headless Blender:
  read the particles, reconstruct, replace the surface object's mesh data), and inside it the
  part that fills the Blender mesh.
The add-on's configuration is saved and given to `surfrec frame`, so both make the same mesh.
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
    totals = []
    for _ in range(args.repeat + 1):  # the first run builds the Reconstructor and is not counted
        addon.cache.clear()
        start = time.perf_counter()
        if bpy.ops.surfrec.reconstruct_frame() != {"FINISHED"}:
            raise SystemExit("blender_remesh: " + settings.message)
        totals.append(time.perf_counter() - start)
    config_path = result_path + ".config.json"
    addon.loader.module().Config(addon.properties.current_config(settings)).save(config_path)
    obj = settings.object
    with open(result_path, "w") as f:
        json.dump({"seconds": totals[1:], "fill_seconds": fill_times[1:], "vertices": len(obj.data.vertices),
                   "faces": len(obj.data.polygons), "config": config_path,
                   "attributes": sorted(a.name for a in obj.data.attributes if not a.name.startswith("."))}, f)


# ---- outside ------------------------------------------------------------------------------------

def cli_times(args, config, frame_path, workdir):
    out = os.path.join(workdir, "cli.vtk")
    command = [args.surfrec, "frame", config, "--input", frame_path, "--output", out, "--threads", str(args.threads)]
    times = []
    for _ in range(args.repeat + 1):
        start = time.perf_counter()
        subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
        times.append(time.perf_counter() - start)
    return command, times[1:]


def blender_run(args, transfer, workdir):
    result = os.path.join(workdir, "blender_%s.json" % ("transfer" if transfer else "plain"))
    command = [args.blender, "-b", "--factory-startup", "--python-exit-code", "1", "--python", os.path.abspath(__file__),
               "--", "--inside-blender", result, "--transfer" if transfer else "--no-transfer"] + sys.argv[1:]
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, env=dict(os.environ, OMP_NUM_THREADS=str(args.threads)))
    with open(result) as f:
        return json.load(f)


def main_outside():
    args = parse_args(sys.argv[1:])
    workdir = args.workdir or tempfile.mkdtemp(prefix="surfrec_blender_bench_")
    os.makedirs(workdir, exist_ok=True)
    frames = [n for n in os.listdir(args.folder) if n.endswith("_%d.bgeo" % args.frame)]
    frame_path = os.path.join(args.folder, sorted(frames)[0])
    print("frame %s, %d threads, median of %d" % (frame_path, args.threads, args.repeat))
    print("| configuration | vertices | `surfrec frame` | Blender re-mesh | of which filling the mesh | ratio |")
    print("|---|---|---|---|---|---|")
    for transfer in (False, True):
        blender = blender_run(args, transfer, workdir)
        command, cli = cli_times(args, blender["config"], frame_path, workdir)
        b, c, fill = (statistics.median(blender["seconds"]), statistics.median(cli),
                      statistics.median(blender["fill_seconds"]))
        name = os.path.basename(args.config) + (" + transfer_attributes" if transfer else "")
        print("| %s | %d | %.3f s | %.3f s | %.3f s | %.2fx |" % (name, blender["vertices"], c, b, fill, b / c))
        print("  cli: %s" % " ".join(command), file=sys.stderr)
        print("  blender attributes: %s" % ", ".join(blender["attributes"]), file=sys.stderr)


if "--inside-blender" in sys.argv:
    argv = sys.argv[sys.argv.index("--") + 1:]
    result_path = argv[argv.index("--inside-blender") + 1]
    transfer = "--transfer" in argv
    rest = [a for i, a in enumerate(argv) if a not in ("--inside-blender", "--transfer", "--no-transfer")
            and (i == 0 or argv[i - 1] != "--inside-blender")]
    in_blender(parse_args(rest), transfer, result_path)
elif __name__ == "__main__":
    main_outside()
