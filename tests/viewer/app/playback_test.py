#!/usr/bin/env python3
"""Playback tests of surfrec-viewer on a mesh sequence: three generated frames reconstructed with
`surfrec batch`, then shown by the sequence player in screenshot mode (--meshes --frame N for a couple
of N, and --play through the sequence), from the simulation folder and from a folder holding only
the meshes; a frame not computed and a corrupt mesh must fail with a message and no image.

usage: playback_test.py VIEWER SURFREC PNG_CHECK WORKDIR
Runs under the current X display, or starts one with xvfb-run (XVFB_RUN) when DISPLAY is unset."""
import json
import os
import re
import shutil
import subprocess
import sys

viewer, surfrec, png_check, work = sys.argv[1:5]

if not os.environ.get("DISPLAY"):
    xvfb = os.environ.get("XVFB_RUN", "xvfb-run")
    os.execvp(xvfb, [xvfb, "-a", "-s", "-screen 0 1280x1024x24", sys.executable] + sys.argv)

shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
data = os.path.join(work, "data")
meshes_only = os.path.join(work, "meshes")
subprocess.run([surfrec, "generate", "-o", data, "--frames", "3"], check=True, stdout=subprocess.DEVNULL)
numbers = sorted(int(m.group(1)) for f in os.listdir(data) if (m := re.match(r"splash_(\d+)\.bgeo$", f)))
assert len(numbers) == 3, numbers
config = os.path.join(work, "config.json")
with open(config, "w") as f:
    json.dump({"particle_radius": 0.025, "smoothing_length": 2.0, "cube_size": 1.0, "iso_value": 0.6}, f)
for out in ([], ["--output-dir", meshes_only]):
    subprocess.run([surfrec, "batch", config, "--folder", data, "--threads", "2", "-q"] + out, check=True)

failures = []


def view(name, folder, flags):
    """Runs the viewer in screenshot mode; returns (completed run, png path)."""
    png = os.path.join(work, name + ".png")
    cmd = [viewer, folder, "--config", config, "--size", "640x400", "--no-ui", "--screenshot", png,
           "--timeout", "120"] + flags
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=180)
    print(name, "exit", run.returncode, run.stdout.strip(), run.stderr.strip())
    return run, png


def check_image(name, run, png):
    if run.returncode != 0 or not os.path.exists(png):
        failures.append(name + ": viewer failed")
        return False
    check = subprocess.run([png_check, "foreground", png, "0.03", "0.25", "0.25", "0.75", "0.75"],
                           capture_output=True, text=True)
    print(check.stdout.strip())
    if check.returncode != 0:
        failures.append(name + ": " + check.stdout.strip())
    return True


# Two frames of the sequence, each the mesh on disk (no reconstruction in the viewer).
def listing(folder):
    return {f: os.path.getmtime(os.path.join(folder, f)) for f in os.listdir(folder)}


before = listing(data)
shown = []
for n in (numbers[0], numbers[-1]):
    name = "frame%d" % n
    run, png = view(name, data, ["--meshes", "--frame", str(n)])
    if check_image(name, run, png):
        shown.append(png)
        if "frame %d" % n not in run.stdout:
            failures.append(name + ": the screenshot line does not name frame %d" % n)
if len(shown) == 2:
    check = subprocess.run([png_check, "differ", "0.003"] + shown, capture_output=True, text=True)
    print(check.stdout.strip())
    if check.returncode != 0:
        failures.append("frames %d and %d give the same image" % (numbers[0], numbers[-1]))
if listing(data) != before:
    failures.append("showing the meshes changed the folder (a reconstruction ran?)")

# Playing from the first frame to the last: every frame shown once, in order.
run, png = view("play", data, ["--meshes", "--frame", str(numbers[0]), "--play", "--fps", "60"])
if check_image("play", run, png):
    m = re.search(r"playback\s+(\d+) frames in", run.stdout)
    if not m or int(m.group(1)) != 2:
        failures.append("play: expected 2 frame changes, got: " + run.stdout.strip())
    if "frame %d" % numbers[-1] not in run.stdout:
        failures.append("play: did not end on the last frame")

# The folder holding only the meshes (batch --output-dir): the same frame looks the same.
run, png = view("meshes_only", meshes_only, ["--frame", str(numbers[-1])])
if check_image("meshes_only", run, png) and len(shown) == 2:
    with open(png, "rb") as a, open(shown[1], "rb") as b:
        if a.read() != b.read():
            failures.append("the mesh folder's frame %d differs from the simulation folder's" % numbers[-1])

# A configuration whose meshes were not computed: the frame is reported, nothing written.
other = os.path.join(work, "other.json")
with open(other, "w") as f:
    json.dump({"particle_radius": 0.025, "smoothing_length": 2.0, "cube_size": 1.0, "iso_value": 0.55}, f)
missing_png = os.path.join(work, "not_computed.png")
run = subprocess.run([viewer, data, "--config", other, "--meshes", "--frame", str(numbers[1]), "--screenshot",
                      missing_png, "--timeout", "60"], capture_output=True, text=True, timeout=120)
print("not computed: exit", run.returncode, run.stderr.strip())
if run.returncode != 2 or "no mesh" not in run.stderr or os.path.exists(missing_png):
    failures.append("a frame not computed did not fail with a message")

# A corrupt mesh in the folder: its frame fails naming the file; the others still show.
corrupt = sorted(f for f in os.listdir(meshes_only) if f.startswith("splash_%d_surface_" % numbers[1]) and f.endswith(".vtk"))
assert len(corrupt) == 1, corrupt
with open(os.path.join(meshes_only, corrupt[0]), "wb") as f:
    f.write(b"# vtk DataFile Version 3.0\ncut short\nBINARY\nDATASET POLYDATA\nPOINTS 99999 float\n\x00\x01")
corrupt_png = os.path.join(work, "corrupt.png")
run = subprocess.run([viewer, meshes_only, "--frame", str(numbers[1]), "--screenshot", corrupt_png, "--timeout", "60"],
                     capture_output=True, text=True, timeout=120)
print("corrupt: exit", run.returncode, run.stderr.strip())
if run.returncode != 2 or corrupt[0] not in run.stderr or os.path.exists(corrupt_png):
    failures.append("a corrupt mesh did not fail with a message naming it")
run, png = view("after_corrupt", meshes_only, ["--frame", str(numbers[0])])
check_image("after_corrupt", run, png)

if failures:
    print("FAILED:\n  " + "\n  ".join(failures))
    sys.exit(1)
print("all playback checks passed")
