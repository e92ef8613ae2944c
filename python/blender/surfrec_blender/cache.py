"""Meshes already made, per particle file and configuration hash (least recently used dropped)."""
import collections
import os

_meshes = collections.OrderedDict()
hits = 0
misses = 0


def key(path, config_hash):
    """The cache key of a frame: its file (with size and modification time, so a rewritten frame
    is made again) and the configuration hash."""
    stat = os.stat(path)
    return (os.path.abspath(path), stat.st_mtime_ns, stat.st_size, config_hash)


def get(k):
    global hits, misses
    mesh = _meshes.get(k)
    if mesh is None:
        misses += 1
        return None
    hits += 1
    _meshes.move_to_end(k)
    return mesh


def put(k, mesh, capacity):
    _meshes[k] = mesh
    _meshes.move_to_end(k)
    while len(_meshes) > max(capacity, 0):
        _meshes.popitem(last=False)


def clear():
    global hits, misses
    _meshes.clear()
    hits = misses = 0


def size():
    return len(_meshes)


def nbytes():
    """Memory held by the cached meshes' arrays."""
    total = 0
    for mesh in _meshes.values():
        total += mesh.vertices.nbytes + mesh.triangles.nbytes + mesh.quads.nbytes + mesh.normals.nbytes
        total += sum(a.nbytes for a in mesh.attributes.values())
    return total
