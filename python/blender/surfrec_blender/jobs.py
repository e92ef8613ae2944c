"""Re-meshing one frame: the request (which file, which configuration), the synchronous path
(headless Blender, rendering) and the background worker the modal operator polls.

At most one reconstruction runs at a time; a new request cancels the running one (surfrec checks
the progress callback about every 50 ms, so it stops quickly) and the newest result wins.
"""
import os
import threading
import time

import bpy

from . import cache, frames, loader, meshdata, properties


class Request:
    """Everything a worker needs, taken from the scene on the main thread."""

    def __init__(self, scene):
        settings = scene.surfrec
        self.scene_name = scene.name
        self.frame = scene.frame_current + settings.frame_offset
        self.path = frames.path_of(bpy.path.abspath(settings.folder), settings.pattern, self.frame)
        surfrec = loader.module()
        self.config = surfrec.Config(properties.current_config(settings))
        self.hash = self.config.hash
        self.key = cache.key(self.path, self.hash)
        self.threads = settings.threads or None


def error_text(error):
    """One line for the panel: surfrec's own message (or the exception's), its lines joined."""
    return " ".join(str(error).split()) or type(error).__name__


_reconstructors = {}


def _reconstructor(config):
    """One Reconstructor per configuration hash for the synchronous path (built once, many frames)."""
    surfrec = loader.module()
    rec = _reconstructors.get(config.hash)
    if rec is None:
        _reconstructors.clear()
        rec = _reconstructors[config.hash] = surfrec.Reconstructor(config)
    return rec


def reconstruct(request, progress=None, reconstructor=None):
    """Reads the frame and reconstructs it (any thread); returns (surfrec.Mesh, seconds)."""
    surfrec = loader.module()
    start = time.perf_counter()
    particles = surfrec.read_particles(request.path)
    rec = reconstructor or surfrec.Reconstructor(request.config)
    mesh = rec.reconstruct(particles, threads=request.threads, progress=progress)
    return mesh, time.perf_counter() - start


def show(scene, request, mesh, seconds=None):
    """Puts the mesh into the scene's surface object (main thread) and says so in the panel."""
    settings = scene.surfrec
    obj = meshdata.surface_object(scene, settings)
    added = meshdata.apply(obj, mesh, smooth=settings.smooth_shading, custom_normals=settings.custom_normals)
    settings.last_hash = request.hash
    how = "cached" if seconds is None else "%.2f s" % seconds
    attributes = (", attributes " + ", ".join(added)) if added else ""
    properties.set_message(settings, "frame %d: %d vertices, %d faces (%s, config %s)%s" % (
        request.frame, len(mesh.vertices), len(mesh.triangles) + len(mesh.quads), how, request.hash, attributes))
    if bpy.app.background:
        print("surfrec:", settings.message)


def show_cached(scene, request):
    """Shows the cached mesh of the request if there is one; True if it did."""
    mesh = cache.get(request.key)
    if mesh is None:
        return False
    show(scene, request, mesh)
    return True


def run_now(scene):
    """Re-meshes the scene's current frame on this thread (cache first). Errors go to the panel;
    returns True on success."""
    settings = scene.surfrec
    try:
        request = Request(scene)
        if show_cached(scene, request):
            return True
        mesh, seconds = reconstruct(request, reconstructor=_reconstructor(request.config))
        cache.put(request.key, mesh, settings.cache_size)
        show(scene, request, mesh, seconds)
        return True
    except Exception as error:
        properties.set_message(settings, error_text(error), error=True)
        if bpy.app.background:
            print("surfrec: error:", settings.message)
        return False


class Job:
    """One reconstruction on a worker thread; the fields are read by the main thread."""

    def __init__(self, request):
        self.request = request
        self.stage = "read"
        self.fraction = -1.0
        self.mesh = None
        self.seconds = 0.0
        self.error = None
        self.cancelled = False
        self.done = False
        self._cancel = threading.Event()
        self._thread = threading.Thread(target=self._run, name="surfrec frame %d" % request.frame, daemon=True)
        self._thread.start()

    def cancel(self):
        self._cancel.set()

    def _progress(self, stage, fraction):
        self.stage, self.fraction = stage, fraction
        return not self._cancel.is_set()

    def _run(self):
        surfrec = loader.module()
        try:
            self.mesh, self.seconds = reconstruct(self.request, progress=self._progress)
        except surfrec.Cancelled:
            self.cancelled = True
        except Exception as error:
            self.error = error_text(error)
        self.done = True


_job = None
monitor_running = False


def start(request):
    """Starts a background job for the request, cancelling the running one."""
    global _job
    if _job is not None and not _job.done:
        _job.cancel()
    _job = Job(request)
    return _job


def current():
    return _job


def cancel():
    if _job is not None and not _job.done:
        _job.cancel()


def finish(job):
    """Called by the monitor on the main thread once `job` is done: caches and shows the result,
    or reports the error. Returns the message."""
    global _job
    if job is _job:
        _job = None
    scene = bpy.data.scenes.get(job.request.scene_name)
    if scene is None:
        return ""
    settings = scene.surfrec
    settings.status = ""
    settings.progress = 0.0
    if job.cancelled:
        properties.set_message(settings, "frame %d: cancelled" % job.request.frame)
    elif job.error:
        properties.set_message(settings, "frame %d: %s" % (job.request.frame, job.error), error=True)
    else:
        cache.put(job.request.key, job.mesh, settings.cache_size)
        if os.path.exists(job.request.path):
            show(scene, job.request, job.mesh, job.seconds)
    return settings.message
