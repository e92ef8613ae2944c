"""The surfrec Blender add-on in real, headless Blender:

    blender -b --factory-startup --python-exit-code 1 --python tests/blender/test_addon.py -- \
        --cli build/cli/surfrec [--addon python/blender/surfrec_blender] [--workdir DIR]

with the surfrec module on $SURFREC_PYTHONPATH (ctest: blender_addon_test). The script starts
Blender again with a fresh, empty user profile (BLENDER_USER_CONFIG, BLENDER_USER_SCRIPTS in a
temporary folder), installs the add-on from a zip there, enables it and checks: the panel's
parameters built from the registry and loaded from a JSON file; re-meshing on frame_set into one
object whose materials stay; the cache; the `velocity` point attribute; errors in the panel rather
than exceptions; the operator; that the add-on's mesh is surfrec's (`surfrec frame` with the saved
configuration writes .obj, Blender's OBJ importer reads the same vertex count); Bake sequence with
`surfrec batch` and the baked meshes per frame; Write Slurm script. Exits 1 on any failure.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import zipfile

import bpy
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
failures = []


def check(condition, what):
    print(("ok    " if condition else "FAIL  ") + what, flush=True)
    if not condition:
        failures.append(what)
    return condition


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    parser = argparse.ArgumentParser(prog="test_addon.py")
    parser.add_argument("--cli", required=True, help="the surfrec program")
    parser.add_argument("--addon", default=os.path.join(ROOT, "python", "blender", "surfrec_blender"))
    parser.add_argument("--workdir", default="")
    return parser.parse_args(argv)


def in_fresh_profile():
    """Runs this script again in a Blender whose user profile is an empty temporary folder;
    returns its exit code (None when this already is that Blender)."""
    if os.environ.get("SURFREC_TEST_PROFILE"):
        return None
    profile = tempfile.mkdtemp(prefix="surfrec_blender_profile_")
    env = dict(os.environ, SURFREC_TEST_PROFILE=profile,
               BLENDER_USER_CONFIG=os.path.join(profile, "config"),
               BLENDER_USER_SCRIPTS=os.path.join(profile, "scripts"))
    try:
        return subprocess.call([bpy.app.binary_path] + sys.argv[1:], env=env)
    finally:
        shutil.rmtree(profile, ignore_errors=True)


def run(command):
    print("run  ", " ".join(command), flush=True)
    return subprocess.run(command, check=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True).stdout


def zip_addon(source, target):
    with zipfile.ZipFile(target, "w") as archive:
        for name in sorted(os.listdir(source)):
            if name.endswith(".py"):
                archive.write(os.path.join(source, name), os.path.join("surfrec_blender", name))
    return target


def install_and_enable(args, workdir):
    profile = os.environ["SURFREC_TEST_PROFILE"]
    archive = zip_addon(args.addon, os.path.join(workdir, "surfrec_blender.zip"))
    bpy.ops.preferences.addon_install(filepath=archive)
    installed = os.path.join(os.environ["BLENDER_USER_SCRIPTS"], "addons", "surfrec_blender", "__init__.py")
    check(os.path.isfile(installed), "the zip installs into the empty profile's addons folder")
    bpy.ops.preferences.addon_enable(module="surfrec_blender")
    check("surfrec_blender" in bpy.context.preferences.addons, "the add-on is enabled")
    module = sys.modules.get("surfrec_blender")
    check(module is not None and module.__file__.startswith(profile), "the enabled add-on is the installed copy")
    check(hasattr(bpy.types.Scene, "surfrec") and hasattr(bpy.ops.surfrec, "reconstruct_frame"),
          "scene.surfrec and bpy.ops.surfrec.reconstruct_frame exist")
    prefs = bpy.context.preferences.addons["surfrec_blender"].preferences
    prefs.cli_path = args.cli
    return module


def mesh_arrays(obj, attribute=None):
    data = obj.data
    vertices = np.empty(len(data.vertices) * 3, np.float32)
    data.vertices.foreach_get("co", vertices)
    if attribute is None:
        return vertices.reshape(-1, 3)
    values = np.empty(len(data.vertices) * 3, np.float32)
    data.attributes[attribute].data.foreach_get("vector", values)
    return vertices.reshape(-1, 3), values.reshape(-1, 3)


def test_panel_properties(settings, config_path):
    import surfrec
    params = settings.params
    schema = surfrec.components()
    for slot in ("kernel", "level_set", "postprocess"):
        for comp in schema[slot]:
            group = getattr(params, slot + "_" + comp["name"], None) if slot != "postprocess" else None
            if slot != "postprocess":
                missing = [p["key"] for p in comp["params"] if not hasattr(group, "p_" + p["key"])]
                check(group is not None and not missing, "panel has every parameter of %s %s" % (slot, comp["name"]))
    settings.config = config_path
    check(not settings.message_is_error, "the configuration file loads (%s)" % settings.message)
    check(abs(params.p_particle_radius - 0.025) < 1e-7 and abs(params.p_cube_size - 1.0) < 1e-7,
          "its values are in the panel")
    check([s.type for s in params.postprocess] == ["taubin"] and params.postprocess[0].step_taubin.p_iterations == 4,
          "its post-processing list is in the panel")
    module = sys.modules["surfrec_blender"]
    saved = module.properties.current_config(settings, for_mesh=False)
    check(surfrec.Config(saved).hash == surfrec.Config(config_path).hash,
          "the panel's configuration has the file's hash (same meshes as the CLI)")


def test_remesh_on_frame_change(settings, scene, module):
    scene.frame_set(1)
    obj = settings.object
    check(obj is not None and len(obj.data.vertices) > 0, "frame_set(1) re-meshes into the surface object (%s)" % settings.message)
    if obj is None:
        return None
    data = obj.data
    check(len(data.edges) * 2 == 3 * len(data.polygons) and not data.validate(verbose=False),
          "the mesh is valid as filled, with the edge table of a closed triangle mesh (E = 3F/2)")
    material = bpy.data.materials.new("water")
    obj.data.materials.append(material)
    mesh_name, first = obj.data.name, mesh_arrays(obj)
    objects_before = len(bpy.data.objects)
    scene.frame_set(2)
    second = mesh_arrays(obj)
    check(len(second) > 0 and (len(second) != len(first) or not np.array_equal(first, second)),
          "frame 2 has another surface (%d vs %d vertices)" % (len(second), len(first)))
    check(settings.object == obj and obj.data.name == mesh_name and len(bpy.data.objects) == objects_before,
          "one object, its mesh data replaced in place")
    check(list(obj.data.materials) == [material], "the material stays")
    hits = module.cache.hits
    scene.frame_set(1)
    check(module.cache.hits == hits + 1 and "cached" in settings.message, "frame 1 again comes from the cache")
    check(np.array_equal(mesh_arrays(obj), first), "the cached frame is the same mesh")
    return obj


def test_velocity(obj):
    attribute = obj.data.attributes.get("velocity")
    check(attribute is not None and attribute.data_type == "FLOAT_VECTOR" and attribute.domain == "POINT",
          "the mesh has a FLOAT_VECTOR point attribute `velocity`")
    if attribute is None:
        return
    _, velocity = mesh_arrays(obj, "velocity")
    check(np.isfinite(velocity).all() and np.abs(velocity).max() > 0, "velocity values are finite and not all zero")


def test_operator_and_errors(settings, scene, folder):
    scene.frame_set(3)
    bpy.ops.surfrec.clear_cache()
    check(bpy.ops.surfrec.reconstruct_frame() == {"FINISHED"} and "cached" not in settings.message
          and len(settings.object.data.vertices) > 0, "bpy.ops.surfrec.reconstruct_frame() re-meshes the frame")
    settings.params.p_cube_size = 0.0
    scene.frame_set(2)
    check(settings.message_is_error and "/cube_size" in settings.message,
          "an invalid parameter is a message naming its key (%s)" % settings.message)
    settings.params.p_cube_size = 1.0
    scene.frame_set(7)
    check(settings.message_is_error and "frame 7" in settings.message and "1-3" in settings.message,
          "a missing frame is a message listing the frames (%s)" % settings.message)
    settings.folder = os.path.join(folder, "no_such_folder")
    scene.frame_set(1)
    check(settings.message_is_error and "no_such_folder" in settings.message, "a missing folder is a message naming it")
    settings.folder = folder
    scene.frame_set(1)
    check(not settings.message_is_error, "fixing the folder re-meshes again")


def test_obj_round_trip(args, settings, scene, module, workdir, folder):
    import surfrec
    scene.frame_set(2)
    vertex_count = len(settings.object.data.vertices)
    config_path = os.path.join(workdir, "addon_config.json")
    surfrec.Config(module.properties.current_config(settings)).save(config_path)
    obj_path = os.path.join(workdir, "frame2.obj")
    run([args.cli, "frame", config_path, "--input", os.path.join(folder, "splash_2.bgeo"), "--output", obj_path])
    check(len(surfrec.read_mesh(obj_path).vertices) == vertex_count,
          "surfrec frame with the add-on's configuration gives the add-on's mesh (%d vertices)" % vertex_count)
    before = set(bpy.data.objects)
    bpy.ops.wm.obj_import(filepath=obj_path)
    imported = [o for o in bpy.data.objects if o not in before]
    check(len(imported) == 1 and len(imported[0].data.vertices) == vertex_count,
          "Blender's OBJ importer reads surfrec's .obj with the same vertex count")
    for obj in imported:
        bpy.data.objects.remove(obj)


def test_bake(settings, scene, workdir):
    import surfrec
    bake_dir = os.path.join(workdir, "bake")
    settings.bake_dir = bake_dir
    scene.frame_start, scene.frame_end = 1, 250  # clipped to the folder's frames 1-3
    check(bpy.ops.surfrec.bake() == {"FINISHED"}, "Bake sequence finishes (%s)" % settings.message)
    config = surfrec.Config(sys.modules["surfrec_blender"].properties.current_config(settings))
    meshes = [config.mesh_path(os.path.join(settings.folder, "splash_%d.bgeo" % n), bake_dir) for n in (1, 2, 3)]
    check(all(os.path.isfile(m) for m in meshes), "surfrec batch wrote the three frames' meshes")
    check(os.path.isfile(os.path.join(bake_dir, "blender_%s.json" % config.hash)), "the frozen configuration is beside them")
    check(settings.source == "BAKED", "after baking the baked meshes are shown")
    for number in (3, 1):
        scene.frame_set(number)
        expected = surfrec.read_mesh(meshes[number - 1])
        obj = settings.object
        check(len(obj.data.vertices) == len(expected.vertices) and os.path.basename(meshes[number - 1]) in settings.message,
              "frame %d shows its baked mesh (%d vertices)" % (number, len(expected.vertices)))
    check("velocity" in settings.object.data.attributes, "the baked mesh brings its velocity attribute")
    settings.source = "LIVE"
    return bake_dir


def test_slurm(settings, bake_dir):
    check(bpy.ops.surfrec.write_slurm() == {"FINISHED"}, "Write Slurm script finishes (%s)" % settings.message)
    scripts = [n for n in os.listdir(bake_dir) if n.endswith(".sbatch")]
    check(len(scripts) == 2 and settings.message.startswith("submit with: sbatch"),
          "it writes the job array and the summary job and shows the sbatch command")


# .vdb volumes are checked in Blender by tests/blender/import_vdb.py, which tests/python/test_vdb.py
# runs on a .vdb written by `surfrec frame` (Volume object, grids, Volume to Mesh of `surface` and
# `density` against surfrec's mesh).


def main():
    code = in_fresh_profile()
    if code is not None:
        sys.exit(code)
    args = parse_args()
    workdir = args.workdir or tempfile.mkdtemp(prefix="surfrec_blender_test_")
    shutil.rmtree(workdir, ignore_errors=True)
    os.makedirs(workdir)
    folder = os.path.join(workdir, "sim")
    run([args.cli, "generate", "--output-dir", folder, "--frames", "3"])
    config_path = os.path.join(workdir, "splash.json")
    with open(config_path, "w") as f:
        json.dump({"particle_radius": 0.025, "cube_size": 1.0,
                   "postprocess": [{"type": "taubin", "params": {"iterations": 4}}]}, f)

    module = install_and_enable(args, workdir)
    scene = bpy.context.scene
    settings = scene.surfrec
    check(module.loader.module() is not None, "the surfrec module imports inside Blender (%s)" % module.loader.error())
    if failures:
        return
    test_panel_properties(settings, config_path)
    settings.folder = folder
    obj = test_remesh_on_frame_change(settings, scene, module)
    if obj is not None:
        test_velocity(obj)
    test_operator_and_errors(settings, scene, folder)
    test_obj_round_trip(args, settings, scene, module, workdir, folder)
    bake_dir = test_bake(settings, scene, workdir)
    test_slurm(settings, bake_dir)
    bpy.ops.preferences.addon_disable(module="surfrec_blender")
    check(not hasattr(bpy.types.Scene, "surfrec"), "the add-on disables cleanly")
    if not args.workdir:
        shutil.rmtree(workdir, ignore_errors=True)


try:
    main()
except SystemExit:
    raise
except Exception:
    import traceback
    traceback.print_exc()
    failures.append("exception")
if failures:
    print("%d check(s) failed: %s" % (len(failures), "; ".join(failures)), flush=True)
    sys.exit(1)
print("all Blender add-on checks passed", flush=True)
