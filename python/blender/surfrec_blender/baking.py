"""Bake sequence (`surfrec batch` writing every frame's mesh to disk) and Write Slurm script
(`surfrec slurm`), run as child processes of the surfrec command line tool, and loading the baked
mesh of the current frame."""
import os
import queue
import re
import shutil
import signal
import subprocess
import threading

import bpy

from . import frames, loader, meshdata, properties

_DONE_LINE = re.compile(r"^\[(\d+)/(\d+)\] frame (\d+) (\w+)")


def cli_path():
    """The surfrec program: the preference, $SURFREC_CLI, or surfrec on PATH."""
    prefs = properties.preferences()
    candidates = [bpy.path.abspath(prefs.cli_path) if prefs and prefs.cli_path else "",
                  os.environ.get("SURFREC_CLI", ""), shutil.which("surfrec") or ""]
    for candidate in candidates:
        if candidate and os.path.isfile(candidate) and os.access(candidate, os.X_OK):
            return candidate
    raise FileNotFoundError("the surfrec program was not found: set it in the add-on preferences "
                            "(surfrec program), in $SURFREC_CLI, or put surfrec on PATH")


def output_dir(settings):
    folder = bpy.path.abspath(settings.folder)
    return bpy.path.abspath(settings.bake_dir) if settings.bake_dir else folder


def frozen_config(settings):
    """Writes the panel's configuration into the bake folder as blender_<hash>.json (the file the
    commands below run with and that reproduces the meshes); returns (path, surfrec.Config)."""
    surfrec = loader.module()
    config = surfrec.Config(properties.current_config(settings))
    folder = output_dir(settings)
    os.makedirs(folder, exist_ok=True)
    path = os.path.join(folder, "blender_%s.json" % config.hash)
    config.save(path)
    return path, config


def frame_range(scene):
    """The scene's frame range in simulation frames, clipped to the frames the folder has
    (None: every frame)."""
    settings = scene.surfrec
    if not settings.bake_scene_range:
        return None
    present = frames.detect(bpy.path.abspath(settings.folder), settings.pattern)
    first = max(scene.frame_start + settings.frame_offset, min(present))
    last = min(scene.frame_end + settings.frame_offset, max(present))
    if first > last:
        raise ValueError("the scene's frames %d-%d (offset %d) hold no simulation frame (%s)" % (
            scene.frame_start, scene.frame_end, settings.frame_offset, frames.describe(present)))
    return "%d:%d" % (first, last)


def _frames_args(scene):
    settings = scene.surfrec
    args = ["--folder", bpy.path.abspath(settings.folder)]
    if settings.pattern:
        args += ["--pattern", settings.pattern]
    span = frame_range(scene)
    if span:
        args += ["--frames", span]
    return args


def batch_command(scene):
    """The `surfrec batch` command line of Bake sequence."""
    settings = scene.surfrec
    config_path, _ = frozen_config(settings)
    command = [cli_path(), "batch", config_path] + _frames_args(scene) + ["--output-dir", output_dir(settings)]
    if settings.threads:
        command += ["--threads", str(settings.threads)]
    if settings.bake_force:
        command.append("--force")
    return command


def slurm_command(scene):
    """The `surfrec slurm` command line of Write Slurm script (cluster settings are in the config)."""
    settings = scene.surfrec
    config_path, _ = frozen_config(settings)
    command = [cli_path(), "slurm", config_path] + _frames_args(scene)
    command += ["--output-dir", output_dir(settings), "--frames-per-task", str(settings.frames_per_task)]
    if settings.max_parallel:
        command += ["--max-parallel", str(settings.max_parallel)]
    return command


class Process:
    """A surfrec child process whose output lines a reader thread collects; `done`/`total` count the
    frames finished as `surfrec batch` reports them."""

    def __init__(self, command):
        self.command = command
        self.lines = []
        self.reported = 0   # frames reported so far (any status)
        self.done = 0       # of which done or skipped (current)
        self.total = 0
        self.failed = 0
        self._queue = queue.Queue()
        self._process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                         stdin=subprocess.DEVNULL, text=True, bufsize=1)
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self):
        for line in self._process.stdout:
            self._queue.put(line.rstrip("\n"))
        self._queue.put(None)

    def poll(self):
        """Takes the new output lines; returns the exit code once the process ended and all its
        output was read, else None."""
        finished = False
        while True:
            try:
                line = self._queue.get_nowait()
            except queue.Empty:
                break
            if line is None:
                finished = True
                continue
            self.lines.append(line)
            match = _DONE_LINE.match(line)
            if match:
                self.reported, self.total = int(match.group(1)), int(match.group(2))
                self.done += match.group(4) in ("done", "skipped")
                self.failed += match.group(4) == "failed"
        if finished or (self._process.poll() is not None and not self._reader.is_alive()):
            self._reader.join()
            return self._process.wait()
        return None

    def wait(self):
        while True:
            code = self.poll()
            if code is not None:
                return code
            self._reader.join(0.05)

    def terminate(self):
        """Stops the child as Ctrl-C does: surfrec batch finishes no further frame, leaves no
        half-written mesh and exits with 130."""
        if self._process.poll() is None:
            self._process.send_signal(signal.SIGINT)

    def summary(self, code):
        """One line for the panel: the last lines that say what happened."""
        errors = [line for line in self.lines if "error" in line.lower() or "failed" in line.lower()]
        tail = [line.strip() for line in self.lines if line.strip()]
        if code == 0:
            return tail[-1] if tail else "done"
        if code == 130:
            return "cancelled: %d of %d frames were done" % (self.done, self.total)
        detail = errors[-1] if errors else (tail[-1] if tail else "no output")
        return "surfrec exited with code %d: %s" % (code, detail.strip())


def baked_mesh_path(scene):
    """The baked mesh of the current frame, as surfrec batch named it."""
    settings = scene.surfrec
    surfrec = loader.module()
    number = scene.frame_current + settings.frame_offset
    particles = frames.path_of(bpy.path.abspath(settings.folder), settings.pattern, number)
    config = surfrec.Config(properties.current_config(settings))
    return number, config, config.mesh_path(particles, output_dir(settings))


def show_baked(scene):
    """Loads the current frame's baked mesh into the surface object; errors go to the panel."""
    settings = scene.surfrec
    surfrec = loader.module()
    try:
        number, config, path = baked_mesh_path(scene)
        if not os.path.exists(path):
            raise FileNotFoundError("frame %d is not baked: %s does not exist (run Bake sequence)" % (number, path))
        mesh = surfrec.read_mesh(path)
        obj = meshdata.surface_object(scene, settings)
        added = meshdata.apply(obj, mesh, smooth=settings.smooth_shading, custom_normals=settings.custom_normals)
        settings.last_hash = config.hash
        attributes = (", attributes " + ", ".join(added)) if added else ""
        properties.set_message(settings, "frame %d: %d vertices from %s%s" % (
            number, len(mesh.vertices), os.path.basename(path), attributes))
        return True
    except Exception as error:
        from .jobs import error_text
        properties.set_message(settings, error_text(error), error=True)
        return False
