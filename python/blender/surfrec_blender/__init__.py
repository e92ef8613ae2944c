"""surfrec for Blender: re-meshes SPH particle frames into one mesh object on frame change, with
the panel built from surfrec's parameter registry, bakes sequences with `surfrec batch` and writes
Slurm job arrays. Needs the surfrec Python module (docs/blender.md)."""

bl_info = {
    "name": "surfrec",
    "author": "surfrec",
    "version": (1, 0, 0),
    "blender": (3, 4, 0),
    "location": "3D View > Sidebar > surfrec",
    "description": "Surface reconstruction of SPH particle fluids: re-mesh on frame change, bake, Slurm",
    "category": "Import-Export",
}

import bpy

from . import handlers, loader, operators, panel, properties, schema

_registered = []   # the registry-built classes and the settings class, in registration order


def _unregister_schema():
    if hasattr(bpy.types.Scene, "surfrec"):
        del bpy.types.Scene.surfrec
    for cls in reversed(_registered):
        bpy.utils.unregister_class(cls)
    _registered.clear()


def register_schema():
    """(Re)imports the surfrec module and (re)builds scene.surfrec from its registry; scene values
    stored under the same names are kept."""
    _unregister_schema()
    prefs = properties.preferences()
    module = loader.load(bpy.path.abspath(prefs.module_path) if prefs and prefs.module_path else "")
    if module is not None:
        params_class = schema.build(module.components())
        built = schema.classes()
    else:
        params_class = properties.empty_params_class()
        built = [params_class]
    built.append(properties.settings_class(params_class))
    for cls in built:
        bpy.utils.register_class(cls)
        _registered.append(cls)
    bpy.types.Scene.surfrec = bpy.props.PointerProperty(type=built[-1])


def register():
    bpy.utils.register_class(properties.SURFREC_AddonPreferences)
    register_schema()
    for cls in operators.classes + panel.classes:
        bpy.utils.register_class(cls)
    handlers.register()


def unregister():
    handlers.unregister()
    for cls in reversed(operators.classes + panel.classes):
        bpy.utils.unregister_class(cls)
    _unregister_schema()
    bpy.utils.unregister_class(properties.SURFREC_AddonPreferences)
