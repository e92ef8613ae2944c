"""The add-on's interactive path in a Blender window (under Xvfb):

    xvfb-run -a blender --factory-startup --enable-event-simulate --python-exit-code 1 \
        --python tests/blender/test_addon_ui.py -- --cli build/cli/surfrec [--workdir DIR]

with the surfrec module on $SURFREC_PYTHONPATH (ctest: blender_addon_ui_test). In the UI a frame
change must not wait for the reconstruction: frame_set returns with the job running on the worker
thread, the modal monitor shows the stage in the status bar and puts the mesh in place when the job
is done; a newer frame change supersedes a running one; Esc (a simulated key press) and the
cancel operator stop a reconstruction; the panels draw in Properties > Scene without errors.
Exits 1 on any failure.
"""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time

import addon_utils
import bpy

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
failures = []
TIMEOUT = 60.0


def check(condition, what):
    print(("ok    " if condition else "FAIL  ") + what, flush=True)
    if not condition:
        failures.append(what)
    return condition


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    parser = argparse.ArgumentParser(prog="test_addon_ui.py")
    parser.add_argument("--cli", required=True)
    parser.add_argument("--workdir", default="")
    return parser.parse_args(argv)


_temporary = []   # the work folder when this script made it


def finish():
    for folder in _temporary:
        shutil.rmtree(folder, ignore_errors=True)
    if failures:
        print("%d check(s) failed: %s" % (len(failures), "; ".join(failures)), flush=True)
    else:
        print("all Blender UI checks passed", flush=True)
    os._exit(1 if failures else 0)


def in_window(function):
    window = bpy.context.window_manager.windows[0]
    with bpy.context.temp_override(window=window, screen=window.screen):
        return function()


def steps(args):
    """A generator of test steps; each yield hands control back to Blender's event loop."""
    addon = sys.modules["surfrec_blender"]
    jobs = addon.jobs
    scene = bpy.context.scene
    settings = scene.surfrec
    window = bpy.context.window_manager.windows[0]

    def idle():
        return jobs.current() is None and not jobs.monitor_running

    def wait_idle():
        start = time.monotonic()
        while not idle() and time.monotonic() - start < TIMEOUT:
            yield
        check(idle(), "the job ends within %.0f s" % TIMEOUT)

    start = time.perf_counter()
    in_window(lambda: scene.frame_set(2))
    returned = time.perf_counter() - start
    check(jobs.current() is not None and not settings.message.startswith("frame 2"),
          "frame_set returns while frame 2 is still being made (%.3f s)" % returned)
    yield from wait_idle()
    check(settings.message.startswith("frame 2:") and "cached" not in settings.message and settings.object is not None
          and len(settings.object.data.vertices) > 0, "the monitor puts frame 2 in place (%s)" % settings.message)

    in_window(lambda: scene.frame_set(1))
    in_window(lambda: scene.frame_set(3))
    yield from wait_idle()
    check(settings.message.startswith("frame 3:"), "a newer frame change supersedes the running one (%s)" % settings.message)

    settings.params.p_cube_size = 0.08  # a slow frame (several seconds), to cancel while it runs
    in_window(lambda: scene.frame_set(1))
    begin = time.monotonic()
    while jobs.current() is not None and not settings.status.startswith("surfrec frame 1") \
            and time.monotonic() - begin < TIMEOUT:
        yield
    check(settings.status.startswith("surfrec frame 1:") and "Esc cancels" in settings.status,
          "the status shows the running stage (%s)" % settings.status)
    window.event_simulate(type="ESC", value="PRESS")
    window.event_simulate(type="ESC", value="RELEASE")
    yield from wait_idle()
    check(settings.message == "frame 1: cancelled", "Esc cancels the running reconstruction (%s)" % settings.message)
    check(settings.status == "", "the status is cleared")

    in_window(lambda: scene.frame_set(2))
    while jobs.current() is not None and not jobs.monitor_running:
        yield
    in_window(lambda: bpy.ops.surfrec.cancel())
    yield from wait_idle()
    check(settings.message == "frame 2: cancelled", "the cancel operator stops it too (%s)" % settings.message)

    settings.params.p_cube_size = 1.0
    in_window(lambda: scene.frame_set(1))
    yield from wait_idle()
    hits = addon.cache.hits
    in_window(lambda: scene.frame_set(3))
    check(addon.cache.hits == hits + 1 and "cached" in settings.message and jobs.current() is None,
          "a cached frame is shown at once, without a job")
    yield from bake_cancel(args, settings, window)
    yield from panels_draw(addon, settings)


def bake_cancel(args, settings, window):
    """Bake sequence in the UI runs surfrec batch in the background; Esc interrupts it."""
    prefs = bpy.context.preferences.addons["surfrec_blender"].preferences
    prefs.cli_path = args.cli
    settings.params.p_cube_size = 0.08
    settings.bake_dir = os.path.join(args.workdir, "bake")
    settings.bake_force = True
    in_window(lambda: bpy.ops.surfrec.bake("INVOKE_DEFAULT"))
    begin = time.monotonic()
    while not settings.status.startswith("surfrec batch") and time.monotonic() - begin < TIMEOUT:
        yield
    check(settings.status.startswith("surfrec batch: 0/"), "the bake runs in the background (%s)" % settings.status)
    window.event_simulate(type="ESC", value="PRESS")
    window.event_simulate(type="ESC", value="RELEASE")
    while settings.status and time.monotonic() - begin < TIMEOUT:
        yield
    check(settings.message.startswith("cancelled:") and settings.source == "LIVE",
          "Esc interrupts surfrec batch (%s)" % settings.message)
    settings.params.p_cube_size = 1.0


def panels_draw(addon, settings):
    """Shows Properties > Scene, where the surfrec panels are; an exception in a draw() reaches
    sys.excepthook, and a drawn panel sets its `is_open` state in the region."""
    errors = []
    previous_hook = sys.excepthook
    sys.excepthook = lambda kind, value, trace: errors.append("%s: %s" % (kind.__name__, value))
    settings.params.postprocess.add().type = "decimate"
    settings.message = "a message long enough to be wrapped over more than one line of the panel, naming /a/path/file.json"
    screen = bpy.context.window_manager.windows[0].screen
    for area in screen.areas:
        if area.type == "PROPERTIES":
            area.spaces[0].context = "SCENE"
            area.tag_redraw()
    for _ in range(40):
        yield
    sys.excepthook = previous_hook
    check(not errors, "the panels draw in Properties > Scene without errors (%s)" % "; ".join(errors))


def main():
    args = parse_args()
    if not args.workdir:
        args.workdir = tempfile.mkdtemp(prefix="surfrec_blender_ui_")
        _temporary.append(args.workdir)
    workdir = args.workdir
    os.makedirs(workdir, exist_ok=True)
    folder = os.path.join(workdir, "sim")
    subprocess.run([args.cli, "generate", "--output-dir", folder, "--frames", "3"], check=True,
                   stdout=subprocess.DEVNULL)
    sys.path.insert(0, os.path.join(ROOT, "python", "blender"))
    addon_utils.enable("surfrec_blender", default_set=True)
    settings = bpy.context.scene.surfrec
    if not check(sys.modules["surfrec_blender"].loader.module() is not None, "the surfrec module imports"):
        finish()
    settings.params.p_particle_radius = 0.025
    settings.folder = folder
    runner = steps(args)
    deadline = time.monotonic() + 4 * TIMEOUT

    def tick():
        try:
            next(runner)
        except StopIteration:
            finish()
        except Exception:
            import traceback
            traceback.print_exc()
            failures.append("exception")
            finish()
        if time.monotonic() > deadline:
            failures.append("timeout")
            finish()
        return 0.05

    bpy.app.timers.register(tick, first_interval=1.0)


main()
