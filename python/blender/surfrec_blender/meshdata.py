"""Putting a surfrec mesh into a Blender mesh: vertices, triangles and quads, smooth shading, and
every per-vertex attribute (velocity as a FLOAT_VECTOR point attribute) through foreach_set."""
import threading

import bpy
import numpy as np

DEFAULT_OBJECT_NAME = "surfrec surface"


def surface_object(scene, settings):
    """The scene's surface object (settings.object), created as an empty mesh when unset."""
    obj = settings.object
    if obj is not None and obj.type == "MESH":
        return obj
    mesh = bpy.data.meshes.new(DEFAULT_OBJECT_NAME)
    obj = bpy.data.objects.new(DEFAULT_OBJECT_NAME, mesh)
    scene.collection.objects.link(obj)
    settings.object = obj
    return obj


def _faces(mesh):
    """Loop vertex indices, loop starts and loop counts of the polygons. uint32, the type Blender
    stores them in: foreach_set then copies the array as it is (with int32 it converts item by
    item, some forty times slower on a 170,000-triangle frame). A mesh of triangles only hands
    over its own triangle array (a view, no copy)."""
    triangles = np.asarray(mesh.triangles, dtype=np.uint32).reshape(-1, 3)
    quads = np.asarray(mesh.quads, dtype=np.uint32).reshape(-1, 4)
    if len(quads) == 0:
        count = len(triangles)
        return triangles.ravel(), np.arange(0, 3 * count, 3, dtype=np.uint32), np.full(count, 3, np.uint32)
    loops = np.concatenate([triangles.ravel(), quads.ravel()])
    totals = np.concatenate([np.full(len(triangles), 3, np.uint32), np.full(len(quads), 4, np.uint32)])
    starts = np.zeros(len(totals), np.uint32)
    if len(totals) > 1:
        np.cumsum(totals[:-1], out=starts[1:])
    return loops, starts, totals


def _attribute_kind(array):
    """(Blender type, foreach field) of a per-vertex array, or None if Blender has no such type."""
    if array.ndim == 2 and array.shape[1] == 3 and array.dtype.kind == "f":
        return "FLOAT_VECTOR", "vector"
    if array.ndim == 1 and array.dtype.kind == "f":
        return "FLOAT", "value"
    if array.ndim == 1 and array.dtype.kind in "iu":
        return "INT", "value"
    return None


def _add_attributes(data, mesh):
    """Adds mesh.attributes as POINT attributes; returns the names added."""
    added = []
    vertex_count = len(data.vertices)
    for name, array in mesh.attributes.items():
        array = np.asarray(array)
        kind = _attribute_kind(array)
        if kind is None or len(array) != vertex_count:
            continue
        old = data.attributes.get(name)
        if old is not None:
            try:
                data.attributes.remove(old)
            except RuntimeError:  # a built-in attribute of the same name: keep Blender's
                continue
        attribute = data.attributes.new(name, kind[0], "POINT")
        dtype = np.int32 if kind[0] == "INT" else np.float32
        attribute.data.foreach_set(kind[1], np.ascontiguousarray(array, dtype=dtype).ravel())
        added.append(name)
    return added


class _EdgeTable(threading.Thread):
    """mesh.edge_table() on its own thread: it runs in C++ without the GIL, so it overlaps with
    Blender copying the vertices, loops and polygons on the calling thread."""

    def __init__(self, mesh):
        super().__init__(daemon=True)
        self._mesh = mesh
        self._result = None
        self._error = None
        self.start()

    def run(self):
        try:
            self._result = self._mesh.edge_table()
        except BaseException as error:  # handed to the caller by result()
            self._error = error

    def result(self):
        self.join()
        if self._error is not None:
            raise self._error
        return self._result


def apply(obj, mesh, smooth=True, custom_normals=False):
    """Replaces the geometry of obj's mesh data with `mesh` (a surfrec.Mesh); the mesh datablock,
    its materials and the object's modifiers stay. Returns the attribute names added."""
    # The edge table from surfrec (linear time, in C++) rather than Blender's calc_edges, which
    # took as long as the whole reconstruction of a frame.
    edge_table = _EdgeTable(mesh)
    data = obj.data
    data.clear_geometry()
    vertices = np.ascontiguousarray(mesh.vertices, dtype=np.float32)
    loops, starts, totals = _faces(mesh)
    data.vertices.add(len(vertices))
    data.vertices.foreach_set("co", vertices.ravel())
    data.loops.add(len(loops))
    data.loops.foreach_set("vertex_index", loops)
    data.polygons.add(len(totals))
    data.polygons.foreach_set("loop_start", starts)
    data.polygons.foreach_set("loop_total", totals)
    if smooth and len(totals):
        data.polygons.foreach_set("use_smooth", np.ones(len(totals), dtype=bool))
    edges, loop_edges = edge_table.result()
    data.edges.add(len(edges))
    data.edges.foreach_set("vertices", edges.ravel())
    data.loops.foreach_set("edge_index", loop_edges)
    added = _add_attributes(data, mesh)
    normals = np.asarray(mesh.normals)
    if custom_normals and len(normals) == len(vertices) and len(vertices):
        data.use_auto_smooth = True
        data.normals_split_custom_set_from_vertices(np.ascontiguousarray(normals, dtype=np.float32).reshape(-1, 3))
    data.update()
    return added
