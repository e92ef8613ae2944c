"""The surfrec panels, drawn from the registry (every parameter of the chosen kernel, neighbour
search, level set, extractor and post steps), in two places: the 3D view's sidebar (N, tab
"surfrec") and Properties > Scene."""
import bpy

from . import cache, frames, loader, properties, schema


def _message(layout, settings):
    if settings.status:
        layout.label(text=settings.status, icon="TIME")
    if settings.message:
        box = layout.box()
        icon = "ERROR" if settings.message_is_error else "INFO"
        words, line = settings.message.split(), ""
        first = True
        for word in words:  # wrap long messages (paths, errors) over several labels
            if len(line) + len(word) > 60 and line:
                box.label(text=line, icon=icon if first else "BLANK1")
                first, line = False, ""
            line = (line + " " + word).strip()
        if line:
            box.label(text=line, icon=icon if first else "BLANK1")


def draw_params(layout, group, params):
    """One editor per parameter; a nullable vector gets a switch (off: null)."""
    for param in params:
        name = schema.prop_name(param["key"])
        if param["kind"] == "vector3" and param.get("default") is None:
            row = layout.row(align=True)
            row.prop(group, schema.use_name(param["key"]), text=param["key"])
            sub = row.row(align=True)
            sub.enabled = getattr(group, schema.use_name(param["key"]))
            sub.prop(group, name, text="")
        else:
            layout.prop(group, name)


class MainPanel:
    bl_label = "surfrec"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.surfrec
        if loader.module() is None:
            layout.label(text="surfrec module not found", icon="ERROR")
            layout.label(text="set its folder in the add-on preferences")
            layout.operator("surfrec.reload_module")
            return
        layout.prop(settings, "folder")
        layout.prop(settings, "pattern")
        if settings.folder:
            layout.label(text=frames.summary(bpy.path.abspath(settings.folder), settings.pattern))
        layout.prop(settings, "frame_offset")
        layout.prop(settings, "object")
        row = layout.row()
        row.prop(settings, "source", expand=True)
        layout.prop(settings, "live")
        row = layout.row(align=True)
        row.operator("surfrec.reconstruct_frame", icon="MOD_FLUIDSIM")
        row.operator("surfrec.cancel", text="", icon="CANCEL")
        if settings.status:
            layout.prop(settings, "progress", text="progress", slider=True)
        _message(layout, settings)


class ConfigPanel:
    bl_label = "Configuration"

    @classmethod
    def poll(cls, context):
        return loader.module() is not None

    def draw(self, context):
        layout = self.layout
        settings = context.scene.surfrec
        layout.prop(settings, "config")
        row = layout.row(align=True)
        row.operator("surfrec.load_config")
        row.operator("surfrec.save_config")
        row.operator("surfrec.defaults")
        if settings.last_hash:
            layout.label(text="mesh shown: config %s" % settings.last_hash)
        params = settings.params
        draw_params(layout, params, schema.schema()["top_level"])
        for slot in schema.SLOTS:
            box = layout.box()
            box.prop(params, slot + "_type", text=schema.SLOT_LABELS[slot])
            kind = getattr(params, slot + "_type")
            draw_params(box, getattr(params, slot + "_" + kind), schema.component(slot, kind)["params"])
        box = layout.box()
        box.label(text="Particle filter")
        draw_params(box, params.particle_filter, schema.schema()["particle_filter"])
        row = layout.row()
        row.prop(params, "output_format")
        row.prop(params, "output_binary")


class PostPanel:
    bl_label = "Post-processing"

    @classmethod
    def poll(cls, context):
        return loader.module() is not None

    def draw(self, context):
        layout = self.layout
        settings = context.scene.surfrec
        steps = settings.params.postprocess
        for index, step in enumerate(steps):
            box = layout.box()
            row = box.row(align=True)
            row.prop(step, "expanded", text="", emboss=False,
                     icon="TRIA_DOWN" if step.expanded else "TRIA_RIGHT")
            row.prop(step, "type", text="")
            up = row.operator("surfrec.post_move", text="", icon="TRIA_UP")
            up.index, up.direction = index, -1
            down = row.operator("surfrec.post_move", text="", icon="TRIA_DOWN")
            down.index, down.direction = index, 1
            row.operator("surfrec.post_remove", text="", icon="X").index = index
            if step.expanded:
                comp = schema.component("postprocess", step.type)
                draw_params(box, getattr(step, "step_" + step.type), comp["params"])
        layout.operator_menu_enum("surfrec.post_add", "type", text="Add step", icon="ADD")
        layout.prop(settings, "transfer_attributes")
        row = layout.row()
        row.prop(settings, "smooth_shading")
        row.prop(settings, "custom_normals")


class SequencePanel:
    bl_label = "Sequence and cluster"
    bl_options = {"DEFAULT_CLOSED"}

    @classmethod
    def poll(cls, context):
        return loader.module() is not None

    def draw(self, context):
        layout = self.layout
        settings = context.scene.surfrec
        params = settings.params
        layout.prop(settings, "threads")
        layout.prop(settings, "cache_size")
        layout.label(text="%d meshes cached, %.1f MB" % (cache.size(), cache.nbytes() / 1e6))
        layout.operator("surfrec.clear_cache")
        box = layout.box()
        box.prop(settings, "bake_dir")
        row = box.row()
        row.prop(settings, "bake_scene_range")
        row.prop(settings, "bake_force")
        box.operator("surfrec.bake", icon="RENDER_ANIMATION")
        box = layout.box()
        box.label(text="Slurm job array")
        box.prop(settings, "frames_per_task")
        box.prop(settings, "max_parallel")
        for key, _, _ in schema.CLUSTER_FIELDS:
            box.prop(params, "cluster_" + key)
        box.operator("surfrec.write_slurm", icon="NETWORK_DRIVE")


# (prefix, space, region, extra class attributes) of each place the panels are shown.
PLACES = (
    ("SURFREC_PT_view3d", {"bl_space_type": "VIEW_3D", "bl_region_type": "UI", "bl_category": "surfrec"}),
    ("SURFREC_PT_scene", {"bl_space_type": "PROPERTIES", "bl_region_type": "WINDOW", "bl_context": "scene"}),
)


def _panel_classes():
    out = []
    for prefix, where in PLACES:
        main_id = prefix + "_main"
        for suffix, body in (("main", MainPanel), ("config", ConfigPanel), ("post", PostPanel),
                             ("sequence", SequencePanel)):
            attributes = dict(where, bl_idname=prefix + "_" + suffix)
            if suffix != "main":
                attributes["bl_parent_id"] = main_id
            out.append(type(prefix + "_" + suffix, (body, bpy.types.Panel), attributes))
    return tuple(out)


classes = _panel_classes()
