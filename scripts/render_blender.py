"""Renders a damsmall frame re-meshed by the surfrec Blender add-on, coloured by the `velocity`
point attribute (docs/images/blender_damsmall.png). Runs inside Blender, headless:

    xvfb-run -a -s "-screen 0 1920x1080x24" blender -b --factory-startup --python scripts/render_blender.py -- \
        [--module build/python] [--folder ../shared/data/sph/damsmall/bgeo] [--config configs/damsmall.json] \
        [--frame 12] [--engine EEVEE|CYCLES] [--samples 32] [--size 1280x720] [--output docs/images/blender_damsmall.png]

Eevee needs an OpenGL context (hence xvfb-run; Mesa's llvmpipe is enough); Cycles renders on the
CPU without one (slower). The add-on is enabled from python/blender of this checkout; the surfrec
module comes from --module (default build/python). The material is what docs/blender.md
describes: Attribute "velocity" -> Vector Math Length -> Map Range (0 .. 95th percentile of the
speed) -> Color Ramp -> Principled BSDF base colour. SPlisHSPlasH scenes are y-up, Blender is
z-up: the surface object is turned 90 degrees about x (its transform, kept across frames).
"""
import argparse
import math
import os
import struct
import sys
import zlib

import addon_utils
import bpy
import mathutils
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(prog="render_blender.py")
    p.add_argument("--module", default=os.path.join(ROOT, "build", "python"))
    p.add_argument("--folder", default=os.path.join(ROOT, "..", "shared", "data", "sph", "damsmall", "bgeo"))
    p.add_argument("--config", default=os.path.join(ROOT, "configs", "damsmall.json"))
    p.add_argument("--frame", type=int, default=12)
    p.add_argument("--engine", choices=["EEVEE", "CYCLES"], default="EEVEE")
    p.add_argument("--samples", type=int, default=32)
    p.add_argument("--size", default="1280x720")
    p.add_argument("--output", default=os.path.join(ROOT, "docs", "images", "blender_damsmall.png"))
    p.add_argument("--colors", type=int, default=256, help="palette size of the written PNG (0: full RGB)")
    return p.parse_args(argv)


def enable_addon(module_folder):
    os.environ["SURFREC_PYTHONPATH"] = os.path.abspath(module_folder)
    addon_dir = os.path.join(ROOT, "python", "blender")
    if addon_dir not in sys.path:
        sys.path.insert(0, addon_dir)
    addon_utils.enable("surfrec_blender", default_set=True)
    if not hasattr(bpy.types.Scene, "surfrec"):
        sys.exit("render_blender: the surfrec add-on did not enable")


def velocity_material(max_speed):
    material = bpy.data.materials.new("surfrec water")
    material.use_nodes = True
    nodes, links = material.node_tree.nodes, material.node_tree.links
    bsdf = nodes["Principled BSDF"]
    attribute = nodes.new("ShaderNodeAttribute")
    attribute.attribute_name = "velocity"
    length = nodes.new("ShaderNodeVectorMath")
    length.operation = "LENGTH"
    scale = nodes.new("ShaderNodeMapRange")
    scale.inputs["From Max"].default_value = max_speed
    ramp = nodes.new("ShaderNodeValToRGB")
    stops = ramp.color_ramp.elements
    stops[0].color = (0.02, 0.10, 0.45, 1.0)
    stops[1].color = (1.0, 0.95, 0.85, 1.0)
    middle = stops.new(0.55)
    middle.color = (0.05, 0.55, 0.85, 1.0)
    links.new(attribute.outputs["Vector"], length.inputs[0])
    links.new(length.outputs["Value"], scale.inputs["Value"])
    links.new(scale.outputs["Result"], ramp.inputs["Fac"])
    links.new(ramp.outputs["Color"], bsdf.inputs["Base Color"])
    bsdf.inputs["Roughness"].default_value = 0.25
    bsdf.inputs["Specular"].default_value = 0.6
    for x, node in enumerate((attribute, length, scale, ramp)):
        node.location = (-1000 + 220 * x, 300)
    return material


def speed_percentile(obj, q=95.0):
    data = obj.data
    values = np.empty(len(data.vertices) * 3, np.float32)
    data.attributes["velocity"].data.foreach_get("vector", values)
    return float(np.percentile(np.linalg.norm(values.reshape(-1, 3), axis=1), q))


def stage(scene, obj):
    """Floor, sun, sky and a camera looking at the surface's bounding box."""
    local = np.empty(len(obj.data.vertices) * 3, np.float32)
    obj.data.vertices.foreach_get("co", local)
    matrix = np.array(obj.matrix_world)
    points = local.reshape(-1, 3) @ matrix[:3, :3].T + matrix[:3, 3]
    low, high = points.min(axis=0), points.max(axis=0)
    centre = (low + high) / 2
    bpy.ops.mesh.primitive_plane_add(size=60, location=(centre[0], centre[1], low[2] - 0.005))
    floor = bpy.context.active_object
    floor_material = bpy.data.materials.new("floor")
    floor_material.diffuse_color = (0.35, 0.35, 0.37, 1.0)
    floor_material.use_nodes = True
    floor_material.node_tree.nodes["Principled BSDF"].inputs["Base Color"].default_value = (0.30, 0.30, 0.32, 1.0)
    floor.data.materials.append(floor_material)
    bpy.ops.object.light_add(type="SUN", rotation=(math.radians(50), math.radians(10), math.radians(35)))
    bpy.context.active_object.data.energy = 4.0
    scene.world = scene.world or bpy.data.worlds.new("World")
    scene.world.use_nodes = True
    scene.world.node_tree.nodes["Background"].inputs["Color"].default_value = (0.55, 0.62, 0.72, 1.0)
    scene.world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.8
    camera_data = bpy.data.cameras.new("camera")
    camera_data.lens = 35
    camera = bpy.data.objects.new("camera", camera_data)
    scene.collection.objects.link(camera)
    extent = float(np.linalg.norm(high - low))
    view = np.array([0.35, -1.0, 0.75])
    camera.location = tuple(centre + view / np.linalg.norm(view) * extent * 1.55)
    direction = camera.location - mathutils.Vector(centre)
    camera.rotation_euler = direction.to_track_quat("Z", "Y").to_euler()
    scene.camera = camera


def _palette(pixels, colors, iterations=8, sample=60000):
    """A k-means palette of `colors` entries for the (N, 3) pixels and each pixel's index."""
    rng = np.random.default_rng(1)
    chosen = pixels[rng.choice(len(pixels), min(sample, len(pixels)), replace=False)]
    palette = chosen[rng.choice(len(chosen), colors, replace=False)].copy()

    def nearest(points):
        out = np.empty(len(points), np.int64)
        for start in range(0, len(points), 32768):
            chunk = points[start:start + 32768]
            d = (chunk ** 2).sum(1)[:, None] - 2 * chunk @ palette.T + (palette ** 2).sum(1)[None, :]
            out[start:start + 32768] = d.argmin(1)
        return out

    for _ in range(iterations):
        labels = nearest(chosen)
        for k in range(colors):
            members = chosen[labels == k]
            if len(members):
                palette[k] = members.mean(0)
    return palette, nearest(pixels)


def write_indexed_png(path, colors):
    """Rewrites the RGB PNG at `path` as an indexed PNG with a `colors`-entry palette."""
    image = bpy.data.images.load(path)
    width, height = image.size
    rgba = np.empty(width * height * 4, np.float32)
    image.pixels.foreach_get(rgba)
    bpy.data.images.remove(image)
    rgb = (np.clip(rgba.reshape(height, width, 4)[::-1, :, :3], 0, 1) * 255).reshape(-1, 3)
    palette, index = _palette(rgb.astype(np.float32), colors)
    rows = np.hstack([np.zeros((height, 1), np.uint8), index.reshape(height, width).astype(np.uint8)])

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 3, 0, 0, 0))
    png += chunk(b"PLTE", np.clip(np.rint(palette), 0, 255).astype(np.uint8).tobytes())
    png += chunk(b"IDAT", zlib.compress(rows.tobytes(), 9)) + chunk(b"IEND", b"")
    with open(path + ".tmp", "wb") as f:
        f.write(png)
    os.replace(path + ".tmp", path)


def main():
    args = parse_args()
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    enable_addon(args.module)
    scene = bpy.context.scene
    settings = scene.surfrec
    settings.config = os.path.abspath(args.config)
    settings.folder = os.path.abspath(args.folder)
    scene.frame_set(args.frame)
    if settings.message_is_error or settings.object is None:
        sys.exit("render_blender: " + settings.message)
    print("render_blender:", settings.message)
    obj = settings.object
    obj.rotation_euler = (math.radians(90), 0, 0)
    bpy.context.view_layer.update()
    obj.data.materials.append(velocity_material(speed_percentile(obj)))
    stage(scene, obj)
    width, height = (int(v) for v in args.size.split("x"))
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = 100
    if args.engine == "EEVEE":
        scene.render.engine = "BLENDER_EEVEE"
        scene.eevee.taa_render_samples = args.samples
        scene.eevee.use_gtao = True
        scene.eevee.use_soft_shadows = True
    else:
        scene.render.engine = "CYCLES"
        scene.cycles.device = "CPU"
        scene.cycles.samples = args.samples
        scene.cycles.use_denoising = True
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGB"
    scene.render.image_settings.compression = 100
    scene.render.filepath = os.path.abspath(args.output)
    bpy.ops.render.render(write_still=True)
    if args.colors:
        write_indexed_png(scene.render.filepath, args.colors)
    print("render_blender: wrote %s (%d KB)" % (scene.render.filepath, os.path.getsize(scene.render.filepath) // 1024))


main()
