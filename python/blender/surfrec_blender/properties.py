"""Scene settings (`scene.surfrec`) and the add-on preferences.

`scene.surfrec.params` is the configuration, built from surfrec's registry (schema.py); the
other settings say where the frames are, which object shows the surface and how it is made.
"""
import json

import bpy

from . import loader, schema

ADDON = __package__


def preferences():
    addon = bpy.context.preferences.addons.get(ADDON)
    return addon.preferences if addon else None


def _reload_module(prefs, _context):
    from . import register_schema
    register_schema()


class SURFREC_AddonPreferences(bpy.types.AddonPreferences):
    bl_idname = ADDON

    module_path: bpy.props.StringProperty(
        name="surfrec module folder", subtype="DIR_PATH", update=_reload_module,
        description="folder holding the surfrec package (e.g. build/python), or the package itself; "
                    "empty: $SURFREC_PYTHONPATH, then sys.path, then the system Python's user site-packages")
    cli_path: bpy.props.StringProperty(
        name="surfrec program", subtype="FILE_PATH",
        description="the surfrec command line tool for Bake sequence and Write Slurm script "
                    "(empty: $SURFREC_CLI, then surfrec on PATH)")

    def draw(self, context):
        layout = self.layout
        layout.prop(self, "module_path")
        layout.prop(self, "cli_path")
        module = loader.module()
        if module is None:
            layout.label(text=loader.error()[:200], icon="ERROR")
        else:
            layout.label(text="surfrec %s from %s" % (module.__version__, module.__path__[0]), icon="CHECKMARK")


def _config_changed(settings, context):
    from . import operators
    operators.load_config(settings)


def _object_poll(settings, obj):
    return obj.type == "MESH"


SOURCES = [("LIVE", "Reconstruct", "re-mesh the particles of the current frame"),
           ("BAKED", "Baked meshes", "load the meshes Bake sequence wrote")]


def settings_class(params_class):
    """scene.surfrec's class, pointing to the registry-built params group."""
    annotations = {
        "folder": bpy.props.StringProperty(name="Simulation folder", subtype="DIR_PATH",
                                           description="folder of the particle frames (SPlisHSPlasH, Houdini, ...)"),
        "pattern": bpy.props.StringProperty(name="Pattern",
                                            description="frame file pattern with {} for the number (empty: detected)"),
        "config": bpy.props.StringProperty(name="Configuration", subtype="FILE_PATH", update=_config_changed,
                                           description="surfrec JSON configuration, the same file the CLI and the viewer use; "
                                                       "setting it loads it into the parameters"),
        "base_json": bpy.props.StringProperty(description="effective configuration of the loaded file", options={"HIDDEN"}),
        "params": bpy.props.PointerProperty(type=params_class),
        "object": bpy.props.PointerProperty(name="Surface object", type=bpy.types.Object, poll=_object_poll,
                                            description="the mesh object whose data is replaced by each frame's surface"),
        "source": bpy.props.EnumProperty(name="Source", items=SOURCES, default="LIVE"),
        "live": bpy.props.BoolProperty(name="Re-mesh on frame change", default=True,
                                       description="reconstruct (or load) the surface whenever the frame changes"),
        "frame_offset": bpy.props.IntProperty(name="Frame offset", default=0,
                                              description="simulation frame = scene frame + offset"),
        "threads": bpy.props.IntProperty(name="Threads", default=0, min=0, max=1024,
                                         description="threads of a reconstruction (0: all)"),
        "transfer_attributes": bpy.props.BoolProperty(
            name="Particle attributes on the mesh", default=True,
            description="add a transfer_attributes step (every float attribute: velocity, ...) when the "
                        "post-processing has none, so the mesh has a `velocity` point attribute"),
        "smooth_shading": bpy.props.BoolProperty(name="Smooth shading", default=True),
        "custom_normals": bpy.props.BoolProperty(name="surfrec normals", default=False,
                                                 description="use surfrec's vertex normals as custom split normals"),
        "cache_size": bpy.props.IntProperty(name="Cached frames", default=64, min=0, max=100000,
                                            description="meshes kept in memory, per frame and configuration hash"),
        "bake_dir": bpy.props.StringProperty(name="Bake folder", subtype="DIR_PATH",
                                             description="where Bake sequence writes the meshes (empty: the frames' folder)"),
        "bake_scene_range": bpy.props.BoolProperty(name="Scene frame range", default=True,
                                                   description="bake the scene's frame range (off: every frame of the folder)"),
        "bake_force": bpy.props.BoolProperty(name="Force", default=False,
                                             description="redo frames whose mesh is current"),
        "frames_per_task": bpy.props.IntProperty(name="Frames per task", default=10, min=1, max=1000000),
        "max_parallel": bpy.props.IntProperty(name="Max parallel tasks", default=0, min=0, max=1000000,
                                              description="at most this many array tasks at once (0: no limit)"),
        "message": bpy.props.StringProperty(name="Message", description="the last result or error"),
        "message_is_error": bpy.props.BoolProperty(),
        "status": bpy.props.StringProperty(description="the running job's stage"),
        "progress": bpy.props.FloatProperty(min=0.0, max=1.0, subtype="FACTOR"),
        "last_hash": bpy.props.StringProperty(description="configuration hash of the mesh shown"),
    }
    return type("SURFREC_PG_settings", (bpy.types.PropertyGroup,), {"__annotations__": annotations})


def empty_params_class():
    return type("SURFREC_PG_params", (bpy.types.PropertyGroup,), {"__annotations__": {}})


def base_config(settings):
    """The loaded file's effective configuration, or surfrec's defaults."""
    if settings.base_json:
        return json.loads(settings.base_json)
    return loader.module().Config().to_dict()


def current_config(settings, for_mesh=True):
    """The configuration the panel shows, as a dict (with the attribute transfer step added when
    `for_mesh` and settings.transfer_attributes ask for it)."""
    config = schema.to_config(settings.params, base_config(settings))
    if for_mesh and settings.transfer_attributes:
        config = schema.with_attribute_transfer(config)
    return config


def set_message(settings, text, error=False):
    settings.message = text
    settings.message_is_error = error
