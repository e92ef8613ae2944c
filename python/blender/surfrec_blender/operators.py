"""Operators: re-mesh the current frame (in the foreground for scripts and headless Blender, on a
worker thread with status-bar progress and Esc to cancel in the UI), configuration load/save,
the post-processing list, Bake sequence and Write Slurm script."""
import json
import os

import bpy

from . import baking, cache, jobs, loader, properties, schema


def load_config(settings):
    """Loads settings.config into the parameters (its effective configuration); errors go to the panel."""
    surfrec = loader.module()
    if surfrec is None or not settings.config:
        return False
    path = bpy.path.abspath(settings.config)
    try:
        effective = surfrec.Config(path).to_dict()
        schema.load_into(settings.params, effective)
        settings.base_json = json.dumps(effective)
        properties.set_message(settings, "loaded %s (config %s)" % (path, surfrec.Config(effective).hash))
        return True
    except Exception as error:
        properties.set_message(settings, jobs.error_text(error), error=True)
        return False


def _module_ready(op, settings):
    if loader.module() is None:
        properties.set_message(settings, loader.error(), error=True)
        op.report({"ERROR"}, loader.error()[:300])
        return False
    return True


def _fail(op, settings, error):
    text = jobs.error_text(error)
    properties.set_message(settings, text, error=True)
    op.report({"ERROR"}, text)
    return {"CANCELLED"}


def redraw_sidebars(context):
    """Redraws the 3D views' sidebars (where the panel is), not the views themselves."""
    for area in context.screen.areas if context.screen else []:
        if area.type == "VIEW_3D":
            for region in area.regions:
                if region.type == "UI":
                    region.tag_redraw()


def _status(context, text):
    workspace = getattr(context, "workspace", None)
    if workspace is not None:
        workspace.status_text_set(text)


class SURFREC_OT_reconstruct_frame(bpy.types.Operator):
    """Re-mesh the current frame with the panel's configuration (Esc cancels)"""
    bl_idname = "surfrec.reconstruct_frame"
    bl_label = "Reconstruct frame"

    def execute(self, context):
        settings = context.scene.surfrec
        if not _module_ready(self, settings):
            return {"CANCELLED"}
        if not jobs.run_now(context.scene):
            self.report({"ERROR"}, settings.message)
            return {"CANCELLED"}
        return {"FINISHED"}

    def invoke(self, context, event):
        settings = context.scene.surfrec
        if bpy.app.background or context.window is None:
            return self.execute(context)
        if not _module_ready(self, settings):
            return {"CANCELLED"}
        try:
            request = jobs.Request(context.scene)
            if jobs.show_cached(context.scene, request):
                return {"FINISHED"}
            jobs.start(request)
        except Exception as error:
            return _fail(self, settings, error)
        if not jobs.monitor_running:
            bpy.ops.surfrec.monitor("INVOKE_DEFAULT")
        return {"FINISHED"}


class SURFREC_OT_monitor(bpy.types.Operator):
    """Follows the background reconstruction: progress in the status bar, Esc cancels"""
    bl_idname = "surfrec.monitor"
    bl_label = "surfrec progress"
    bl_options = {"INTERNAL"}

    def invoke(self, context, event):
        jobs.monitor_running = True
        self._timer = context.window_manager.event_timer_add(0.1, window=context.window)
        context.window_manager.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def _end(self, context):
        jobs.monitor_running = False
        context.window_manager.event_timer_remove(self._timer)
        _status(context, None)
        redraw_sidebars(context)

    def modal(self, context, event):
        job = jobs.current()
        if job is None:
            self._end(context)
            return {"FINISHED"}
        if event.type == "ESC" and event.value == "PRESS":
            jobs.cancel()
            return {"RUNNING_MODAL"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        if job.done:
            message = jobs.finish(job)
            if jobs.current() is None:
                self._end(context)
                if job.error:
                    self.report({"ERROR"}, message)
                return {"FINISHED"}
            return {"PASS_THROUGH"}
        scene = bpy.data.scenes.get(job.request.scene_name)
        fraction = "" if job.fraction < 0 else " %d %%" % round(100 * job.fraction)
        text = "surfrec frame %d: %s%s (Esc cancels)" % (job.request.frame, job.stage, fraction)
        _status(context, text)
        if scene is not None:
            scene.surfrec.status = text
            scene.surfrec.progress = max(job.fraction, 0.0)
        redraw_sidebars(context)
        return {"PASS_THROUGH"}


class SURFREC_OT_cancel(bpy.types.Operator):
    """Cancel the running reconstruction"""
    bl_idname = "surfrec.cancel"
    bl_label = "Cancel"

    def execute(self, context):
        jobs.cancel()
        return {"FINISHED"}


class SURFREC_OT_load_config(bpy.types.Operator):
    """Load the configuration file into the parameters"""
    bl_idname = "surfrec.load_config"
    bl_label = "Load"

    def execute(self, context):
        settings = context.scene.surfrec
        if not _module_ready(self, settings):
            return {"CANCELLED"}
        if not settings.config:
            return _fail(self, settings, ValueError("no configuration file set"))
        return {"FINISHED"} if load_config(settings) else {"CANCELLED"}


class SURFREC_OT_save_config(bpy.types.Operator):
    """Save the parameters as the configuration file (effective values, for the CLI and the viewer)"""
    bl_idname = "surfrec.save_config"
    bl_label = "Save"

    def execute(self, context):
        settings = context.scene.surfrec
        if not _module_ready(self, settings):
            return {"CANCELLED"}
        if not settings.config:
            return _fail(self, settings, ValueError("no configuration file set: type a path to save to"))
        path = bpy.path.abspath(settings.config)
        try:
            config = loader.module().Config(properties.current_config(settings, for_mesh=False))
            config.save(path)
            settings.base_json = json.dumps(config.to_dict())
        except Exception as error:
            return _fail(self, settings, error)
        properties.set_message(settings, "saved %s (config %s)" % (path, config.hash))
        return {"FINISHED"}


class SURFREC_OT_defaults(bpy.types.Operator):
    """Reset every parameter to surfrec's defaults"""
    bl_idname = "surfrec.defaults"
    bl_label = "Defaults"

    def execute(self, context):
        settings = context.scene.surfrec
        if not _module_ready(self, settings):
            return {"CANCELLED"}
        defaults = loader.module().Config().to_dict()
        schema.load_into(settings.params, defaults)
        settings.base_json = ""
        properties.set_message(settings, "defaults")
        return {"FINISHED"}


class SURFREC_OT_post_add(bpy.types.Operator):
    """Append a post-processing step"""
    bl_idname = "surfrec.post_add"
    bl_label = "Add step"

    type: bpy.props.EnumProperty(items=lambda self, context: [
        (c["name"], c["name"], c["description"]) for c in schema.components("postprocess")])

    def execute(self, context):
        item = context.scene.surfrec.params.postprocess.add()
        item.type = self.type
        return {"FINISHED"}


class SURFREC_OT_post_remove(bpy.types.Operator):
    """Remove this post-processing step"""
    bl_idname = "surfrec.post_remove"
    bl_label = "Remove step"
    bl_options = {"INTERNAL"}

    index: bpy.props.IntProperty()

    def execute(self, context):
        context.scene.surfrec.params.postprocess.remove(self.index)
        return {"FINISHED"}


class SURFREC_OT_post_move(bpy.types.Operator):
    """Move this post-processing step up or down"""
    bl_idname = "surfrec.post_move"
    bl_label = "Move step"
    bl_options = {"INTERNAL"}

    index: bpy.props.IntProperty()
    direction: bpy.props.IntProperty(default=-1)

    def execute(self, context):
        steps = context.scene.surfrec.params.postprocess
        target = self.index + self.direction
        if 0 <= target < len(steps):
            steps.move(self.index, target)
        return {"FINISHED"}


class SURFREC_OT_clear_cache(bpy.types.Operator):
    """Forget the cached meshes"""
    bl_idname = "surfrec.clear_cache"
    bl_label = "Clear cache"

    def execute(self, context):
        cache.clear()
        properties.set_message(context.scene.surfrec, "cache cleared")
        return {"FINISHED"}


class SURFREC_OT_bake(bpy.types.Operator):
    """Reconstruct the frame range with `surfrec batch` into the bake folder, then show the baked meshes"""
    bl_idname = "surfrec.bake"
    bl_label = "Bake sequence"

    _process = None

    def _start(self, context):
        settings = context.scene.surfrec
        command = baking.batch_command(context.scene)
        properties.set_message(settings, "running " + " ".join(command))
        return baking.Process(command)

    def _finish(self, context, code):
        settings = context.scene.surfrec
        summary = self._process.summary(code)
        if code != 0:
            properties.set_message(settings, summary, error=True)
            self.report({"ERROR"}, summary)
            return {"CANCELLED"}
        settings.source = "BAKED"
        baking.show_baked(context.scene)
        properties.set_message(settings, "baked %d frames into %s; showing the baked meshes" % (
            self._process.total, baking.output_dir(settings)))
        return {"FINISHED"}

    def execute(self, context):
        settings = context.scene.surfrec
        if not _module_ready(self, settings):
            return {"CANCELLED"}
        try:
            self._process = self._start(context)
        except Exception as error:
            return _fail(self, settings, error)
        return self._finish(context, self._process.wait())

    def invoke(self, context, event):
        settings = context.scene.surfrec
        if bpy.app.background or context.window is None:
            return self.execute(context)
        if not _module_ready(self, settings):
            return {"CANCELLED"}
        try:
            self._process = self._start(context)
        except Exception as error:
            return _fail(self, settings, error)
        self._timer = context.window_manager.event_timer_add(0.2, window=context.window)
        context.window_manager.modal_handler_add(self)
        context.window_manager.progress_begin(0, 1)
        return {"RUNNING_MODAL"}

    def _end(self, context):
        context.window_manager.event_timer_remove(self._timer)
        context.window_manager.progress_end()
        context.scene.surfrec.status = ""
        _status(context, None)

    def modal(self, context, event):
        if event.type == "ESC" and event.value == "PRESS":
            self._process.terminate()
            return {"RUNNING_MODAL"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        code = self._process.poll()
        if code is not None:
            self._end(context)
            return self._finish(context, code)
        process, settings = self._process, context.scene.surfrec
        fraction = process.reported / process.total if process.total else 0.0
        text = "surfrec batch: %d/%s frames%s (Esc cancels)" % (
            process.reported, process.total or "?", ", %d failed" % process.failed if process.failed else "")
        settings.status, settings.progress = text, fraction
        context.window_manager.progress_update(fraction)
        _status(context, text)
        redraw_sidebars(context)
        return {"PASS_THROUGH"}


class SURFREC_OT_write_slurm(bpy.types.Operator):
    """Write the sbatch job array (and its summary job) that runs the frame range on a cluster"""
    bl_idname = "surfrec.write_slurm"
    bl_label = "Write Slurm script"

    def execute(self, context):
        settings = context.scene.surfrec
        if not _module_ready(self, settings):
            return {"CANCELLED"}
        try:
            process = baking.Process(baking.slurm_command(context.scene))
            code = process.wait()
        except Exception as error:
            return _fail(self, settings, error)
        if code != 0:
            return _fail(self, settings, RuntimeError(process.summary(code)))
        submit = [line for line in process.lines if line.startswith("submit with")]
        properties.set_message(settings, submit[0] if submit else process.summary(code))
        self.report({"INFO"}, settings.message)
        return {"FINISHED"}


class SURFREC_OT_reload_module(bpy.types.Operator):
    """Look for the surfrec Python module again (after installing it or setting its folder)"""
    bl_idname = "surfrec.reload_module"
    bl_label = "Find surfrec module"

    def execute(self, context):
        from . import register_schema
        register_schema()
        return {"FINISHED"}


classes = (SURFREC_OT_reconstruct_frame, SURFREC_OT_monitor, SURFREC_OT_cancel, SURFREC_OT_load_config,
           SURFREC_OT_save_config, SURFREC_OT_defaults, SURFREC_OT_post_add, SURFREC_OT_post_remove,
           SURFREC_OT_post_move, SURFREC_OT_clear_cache, SURFREC_OT_bake, SURFREC_OT_write_slurm,
           SURFREC_OT_reload_module)
