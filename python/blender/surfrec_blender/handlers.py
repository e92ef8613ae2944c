"""The frame-change handler: re-mesh (or load the baked mesh of) the new frame.

Headless Blender (`blender -b`) and renders re-mesh on the spot, so `scene.frame_set(n)` returns
with frame n's surface in place; in the UI a cached frame is shown at once and any other frame is
reconstructed on the worker thread, followed by the modal monitor (status bar, Esc)."""
import bpy
from bpy.app.handlers import persistent

from . import baking, jobs, loader, properties

_rendering = False


def _start_monitor():
    """Starts the modal monitor in the first window (from a timer: handlers cannot run operators)."""
    if jobs.monitor_running or jobs.current() is None:
        return None
    window = bpy.context.window_manager.windows[0] if bpy.context.window_manager.windows else None
    if window is not None:
        with bpy.context.temp_override(window=window, screen=window.screen):
            bpy.ops.surfrec.monitor("INVOKE_DEFAULT")
    return None


def remesh(scene):
    settings = scene.surfrec
    if settings.source == "BAKED":
        baking.show_baked(scene)
        return
    if bpy.app.background or _rendering:
        jobs.run_now(scene)
        return
    try:
        request = jobs.Request(scene)
        if jobs.show_cached(scene, request):
            jobs.cancel()
            return
        jobs.start(request)
    except Exception as error:
        properties.set_message(settings, jobs.error_text(error), error=True)
        return
    if not jobs.monitor_running:
        bpy.app.timers.register(_start_monitor, first_interval=0.0)


@persistent
def on_frame_change(scene, depsgraph=None):
    settings = getattr(scene, "surfrec", None)
    if settings is None or not settings.live or not settings.folder or loader.module() is None:
        return
    remesh(scene)


@persistent
def on_render_init(scene, depsgraph=None):
    global _rendering
    _rendering = True


@persistent
def on_render_end(scene, depsgraph=None):
    global _rendering
    _rendering = False


_HANDLERS = (
    (bpy.app.handlers.frame_change_post, on_frame_change),
    (bpy.app.handlers.render_init, on_render_init),
    (bpy.app.handlers.render_complete, on_render_end),
    (bpy.app.handlers.render_cancel, on_render_end),
)


def register():
    for handler_list, function in _HANDLERS:
        if function not in handler_list:
            handler_list.append(function)


def unregister():
    for handler_list, function in _HANDLERS:
        if function in handler_list:
            handler_list.remove(function)
