#!/usr/bin/env python3
"""Screenshot tests of surfrec-viewer: one PNG per display mode of a generated splash scene, each
checked for visible content in the expected place, every pair of modes checked to differ, and a
missing frame checked to fail with a message.

usage: screenshot_test.py VIEWER SURFREC PNG_CHECK WORKDIR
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
subprocess.run([surfrec, "generate", "-o", data, "--frames", "2"], check=True, stdout=subprocess.DEVNULL)
numbers = sorted(int(m.group(1)) for f in os.listdir(data) if (m := re.match(r"splash_(\d+)\.bgeo$", f)))
assert len(numbers) == 2, numbers
frame = numbers[-1]
config = os.path.join(work, "config.json")
with open(config, "w") as f:
    json.dump({"particle_radius": 0.025, "smoothing_length": 2.0, "cube_size": 1.0, "iso_value": 0.6}, f)

modes = {
    "surface": [],
    "wireframe": ["--wireframe"],
    "flat": ["--flat"],
    "spheres": ["--particles", "spheres", "--hide-mesh"],
    "gaussians": ["--particles", "gaussians", "--hide-mesh"],
    "transparent": ["--opacity", "0.35", "--particles", "spheres"],
}
failures = []
images = []
for name, flags in modes.items():
    png = os.path.join(work, name + ".png")
    cmd = [viewer, data, "--config", config, "--frame", str(frame), "--size", "640x400", "--no-ui",
           "--screenshot", png, "--timeout", "240"] + flags
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    print(name, "exit", run.returncode, run.stdout.strip(), run.stderr.strip())
    if run.returncode != 0 or not os.path.exists(png):
        failures.append(name + ": viewer failed")
        continue
    images.append(png)
    # The fitted scene covers a good part of the image, centred.
    check = subprocess.run([png_check, "foreground", png, "0.03", "0.3", "0.3", "0.7", "0.7"], capture_output=True, text=True)
    print(check.stdout.strip())
    if check.returncode != 0:
        failures.append(name + ": " + check.stdout.strip())

if len(images) == len(modes):
    check = subprocess.run([png_check, "differ", "0.003"] + images, capture_output=True, text=True)
    print(check.stdout.strip())
    if check.returncode != 0:
        failures.append("some modes give the same image")

# The mesh of the screenshot run was written under the same name as `surfrec frame` would write.
meshes = [f for f in os.listdir(data) if f.startswith("splash_%d_surface_" % frame) and f.endswith(".vtk")]
if len(meshes) != 1:
    failures.append("expected one mesh of frame %d in the folder, found %s" % (frame, meshes))

# A missing frame: non-zero exit, a message naming the frame, no image.
missing_png = os.path.join(work, "missing.png")
run = subprocess.run([viewer, data, "--frame", "999", "--screenshot", missing_png], capture_output=True, text=True, timeout=120)
print("missing frame: exit", run.returncode, run.stderr.strip())
if run.returncode == 0 or "999" not in run.stderr or os.path.exists(missing_png):
    failures.append("a missing frame did not fail with a message")

# An invalid parameter: non-zero exit naming the key.
bad = os.path.join(work, "bad.json")
with open(bad, "w") as f:
    json.dump({"iso_value": 3}, f)
run = subprocess.run([viewer, data, "--config", bad, "--screenshot", missing_png], capture_output=True, text=True, timeout=120)
print("invalid config: exit", run.returncode, run.stderr.strip())
if run.returncode == 0 or "/iso_value" not in run.stderr:
    failures.append("an invalid configuration did not fail with a message naming the key")

if failures:
    print("FAILED:\n  " + "\n  ".join(failures))
    sys.exit(1)
print("all screenshot checks passed")
