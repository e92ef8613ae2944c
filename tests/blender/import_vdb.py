"""Run inside Blender: imports a surfrec .vdb as a Volume object and checks its grids.

    blender -b --factory-startup --python-exit-code 1 --python tests/blender/import_vdb.py -- FILE.vdb \\
        [ISO XMIN YMIN ZMIN XMAX YMAX ZMAX TOLERANCE]

With the iso value c and the bounds of surfrec's mesh of the same frame, the surfaces Blender's
Volume to Mesh modifier makes of the `surface` grid (threshold 0) and of the `density` grid
(threshold c) must have the same bounds within TOLERANCE. Prints "surfrec vdb import: ok" and exits 0 when all holds.
"""
import sys

import bpy


def import_volume(path):
    bpy.ops.object.volume_import(filepath=path, align="WORLD", location=(0, 0, 0))
    obj = bpy.context.active_object
    assert obj is not None and obj.type == "VOLUME", f"no Volume object made from {path}"
    volume = obj.data
    assert volume.grids.load(), f"Blender could not load the grids of {path}: {volume.grids.error_message}"
    grids = {grid.name: grid for grid in volume.grids}
    assert {"surface", "phi", "density"} <= set(grids) <= {"surface", "phi", "density", "velocity"}, \
        f"grids {sorted(grids)}"
    for name, grid in grids.items():
        expected = "VECTOR_FLOAT" if name == "velocity" else "FLOAT"
        assert grid.data_type == expected, f"{name}: {grid.data_type}"
        assert grid.load(), f"{name} did not load"
    assert min(obj.dimensions) > 0, f"empty bounds {tuple(obj.dimensions)}"
    return obj


def volume_to_mesh_bounds(volume_obj, grid, threshold):
    """Bounds of the mesh Blender's Volume to Mesh modifier makes of one grid."""
    target = bpy.data.objects.new(f"from_{grid}", bpy.data.meshes.new(f"from_{grid}"))
    bpy.context.scene.collection.objects.link(target)
    modifier = target.modifiers.new("volume_to_mesh", "VOLUME_TO_MESH")
    modifier.object = volume_obj
    modifier.grid_name = grid
    modifier.threshold = threshold
    modifier.resolution_mode = "GRID"
    evaluated = target.evaluated_get(bpy.context.evaluated_depsgraph_get())
    mesh = evaluated.to_mesh()
    assert len(mesh.polygons) > 0, f"Volume to Mesh made nothing of grid {grid}"
    coords = [v.co for v in mesh.vertices]
    low = [min(c[a] for c in coords) for a in range(3)]
    high = [max(c[a] for c in coords) for a in range(3)]
    evaluated.to_mesh_clear()
    return low, high


def main(path, iso_value, expected_bounds, tolerance):
    obj = import_volume(path)
    if expected_bounds:
        for grid, threshold in (("surface", 0.0), ("density", iso_value)):
            low, high = volume_to_mesh_bounds(obj, grid, threshold)
            for a in range(3):
                assert abs(low[a] - expected_bounds[a]) <= tolerance, f"{grid}: min {low} vs {expected_bounds[:3]}"
                assert abs(high[a] - expected_bounds[3 + a]) <= tolerance, f"{grid}: max {high} vs {expected_bounds[3:]}"
    print(f"surfrec vdb import: ok (grids {sorted(g.name for g in obj.data.grids)}, bounds "
          f"{tuple(round(d, 3) for d in obj.dimensions)})")


if __name__ == "__main__":
    args = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    if len(args) not in (1, 9):
        print("usage: blender -b --python import_vdb.py -- FILE.vdb [ISO XMIN YMIN ZMIN XMAX YMAX ZMAX TOL]",
              file=sys.stderr)
        sys.exit(2)
    try:
        numbers = [float(a) for a in args[1:]]
        main(args[0], numbers[0] if numbers else 0.0, numbers[1:7], numbers[7] if numbers else 0.0)
    except AssertionError as e:
        print(f"surfrec vdb import: FAILED: {e}", file=sys.stderr)
        sys.exit(1)
