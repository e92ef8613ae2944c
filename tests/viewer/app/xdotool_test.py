#!/usr/bin/env python3
"""End-to-end input test of surfrec-viewer: starts it with --camera-log on a generated scene, drags
the mouse, scrolls and presses keys with xdotool, and checks that the logged camera and display
state changed the expected way.

usage: xdotool_test.py VIEWER SURFREC XDOTOOL WORKDIR
Runs under the current X display, or starts one with xvfb-run (XVFB_RUN) when DISPLAY is unset."""
import json
import os
import shutil
import subprocess
import sys
import time

viewer, surfrec, xdotool, work = sys.argv[1:5]

if not os.environ.get("DISPLAY"):
    xvfb = os.environ.get("XVFB_RUN", "xvfb-run")
    os.execvp(xvfb, [xvfb, "-a", "-s", "-screen 0 1280x1024x24", sys.executable] + sys.argv)

shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
data = os.path.join(work, "data")
subprocess.run([surfrec, "generate", "-o", data, "--frames", "1"], check=True, stdout=subprocess.DEVNULL)
config = os.path.join(work, "config.json")
with open(config, "w") as f:
    json.dump({"particle_radius": 0.025, "cube_size": 1.0}, f)
log = os.path.join(work, "camera.jsonl")


def states():
    if not os.path.exists(log):
        return []
    with open(log) as f:
        return [json.loads(line) for line in f if line.strip()]


def wait_for(predicate, what, seconds=120):
    deadline = time.time() + seconds
    while time.time() < deadline:
        s = states()
        if s and predicate(s):
            return s[-1]
        time.sleep(0.2)
    raise SystemExit("timed out waiting for " + what + "; log: " + json.dumps(states()[-3:]))


def settle():
    """The newest state once the log has not changed for two checks in a row (a busy machine may
    take a while to process the queued X events)."""
    count, stable = -1, 0
    while True:
        time.sleep(0.5)
        s = states()
        stable = stable + 1 if len(s) == count else 0
        count = len(s)
        if stable >= 2:
            return s[-1]


def xdo(*args):
    subprocess.run([xdotool] + [str(a) for a in args], check=True)


proc = subprocess.Popen([viewer, data, "--config", config, "--size", "1280x800", "--camera-log", log],
                        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
failures = []
try:
    wid = subprocess.run([xdotool, "search", "--sync", "--name", "^surfrec-viewer$"], capture_output=True, text=True,
                         timeout=60, check=True).stdout.split()[0]
    # The camera is fitted to the mesh once the first reconstruction is shown: the distance changes.
    wait_for(lambda s: len(s) >= 2 and s[-1]["distance"] != s[0]["distance"], "the first mesh")
    start = settle()
    print("start", start)

    # Left drag over the 3D view (between the panels): +100 px right, +40 px down.
    xdo("mousemove", "--window", wid, 640, 300)
    time.sleep(0.3)
    xdo("mousedown", 1)
    for _ in range(10):
        xdo("mousemove_relative", "--", 10, 4)
        time.sleep(0.05)
    xdo("mouseup", 1)
    dragged = settle()
    print("after drag", dragged)
    if not dragged["yaw"] > start["yaw"] + 10:
        failures.append("dragging right did not increase the yaw")
    if not dragged["pitch"] > start["pitch"] + 4:
        failures.append("dragging down did not increase the pitch")
    if abs(dragged["distance"] - start["distance"]) > 1e-6 * start["distance"]:
        failures.append("dragging changed the distance")

    # Wheel up twice: closer by 0.9^2.
    xdo("click", 4)
    xdo("click", 4)
    zoomed = settle()
    print("after wheel", zoomed)
    if not abs(zoomed["distance"] / dragged["distance"] - 0.81) < 0.02:
        failures.append("two wheel steps did not zoom in by 0.81")

    # Keys: minus zooms out, Right orbits +5 degrees, w toggles wireframe, p shows particles.
    xdo("key", "minus")
    xdo("key", "Right")
    xdo("key", "w")
    xdo("key", "p")
    keyed = settle()
    print("after keys", keyed)
    if not abs(keyed["distance"] / zoomed["distance"] - 1 / 0.9) < 0.02:
        failures.append("minus did not zoom out by one step")
    yaw_step = (keyed["yaw"] - zoomed["yaw"] + 180) % 360 - 180
    if not abs(yaw_step - 5) < 0.01:
        failures.append("Right did not orbit by 5 degrees (got %.3f)" % yaw_step)
    if keyed["wireframe"] is not True:
        failures.append("w did not switch wireframe on")
    if keyed["particles"] != 1:
        failures.append("p did not switch to sphere particles")

    # r resets the orientation to the defaults and the distance to the fitted one.
    xdo("key", "r")
    reset = settle()
    print("after reset", reset)
    if not (abs(reset["yaw"] - 30) < 1e-3 and abs(reset["pitch"] - 20) < 1e-3):
        failures.append("r did not reset yaw and pitch")
    if not abs(reset["distance"] - start["distance"]) < 1e-4 * start["distance"]:
        failures.append("r did not restore the fitted distance")
    # A click on the "wireframe (W)" checkbox of the View panel (fixed layout: no ini file, fixed
    # window size) switches it off again.
    xdo("mousemove", "--window", wid, 1044, 224)
    time.sleep(0.3)
    xdo("click", 1)
    clicked = settle()
    print("after checkbox click", clicked)
    if clicked["wireframe"] is not False:
        failures.append("clicking the wireframe checkbox did not switch it off")
    if proc.poll() is not None:
        failures.append("the viewer exited")
finally:
    proc.terminate()
    try:
        out, _ = proc.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, _ = proc.communicate()
    if out.strip():
        print("viewer output:", out.strip()[-2000:])

if failures:
    print("FAILED:\n  " + "\n  ".join(failures))
    sys.exit(1)
print("all input checks passed")
