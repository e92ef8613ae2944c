#!/usr/bin/env python3
"""Writes the small seed corpora of the fuzz targets into tests/fuzz/corpus/<target>/.

Real simulator files are cut to a representative prefix (their headers and the first points,
with the counts rewritten so the file stays valid); the rest are small generated files in every
layout the parsers handle. Run from anywhere: make_seeds.py [SHARED_DATA_FOLDER]
"""
import gzip
import json
import os
import struct
import sys

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
DATA = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "..", "shared", "data")
CORPUS = os.path.join(ROOT, "tests", "fuzz", "corpus")


def put(target, name, data):
    folder = os.path.join(CORPUS, target)
    os.makedirs(folder, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(folder, name), "wb") as f:
        f.write(data)


def points(n):
    return [(0.1 * (i % 5), 0.1 * ((i // 5) % 5), 0.1 * (i // 25)) for i in range(n)]


# --- BGEO ----------------------------------------------------------------------------------
def bgeo_prefix(raw, keep):
    """The header and attribute table of a plain BGEO v5 file and its first `keep` points."""
    counts = list(struct.unpack(">8i", raw[9:41]))
    pos = 41
    record = 16
    for _ in range(counts[4]):
        (length,) = struct.unpack(">H", raw[pos:pos + 2])
        pos += 2 + length
        size, kind = struct.unpack(">Hi", raw[pos:pos + 6])
        pos += 6 + 4 * size
        record += 4 * size
    keep = min(keep, counts[0])
    counts[0] = keep
    return raw[:9] + struct.pack(">8i", *counts) + raw[41:pos] + raw[pos:pos + keep * record] + b"\x00\xff"


def bgeo_generated(n, attributes):
    out = bytearray(b"BgeoV" + struct.pack(">i", 5))
    out += struct.pack(">8i", n, 0, 0, 0, len(attributes), 0, 0, 0)
    for name, size, kind in attributes:
        out += struct.pack(">H", len(name)) + name.encode() + struct.pack(">Hi", size, kind)
        if kind == 4:  # index attribute: string table instead of defaults
            out += struct.pack(">i", 2) + struct.pack(">H", 3) + b"one" + struct.pack(">H", 3) + b"two"
        else:
            out += b"\x00" * (4 * size)
    for i, p in enumerate(points(n)):
        out += struct.pack(">4f", *p, 1.0)
        for name, size, kind in attributes:
            for c in range(size):
                out += struct.pack(">i", i) if kind in (1, 4) else struct.pack(">f", 0.5 * i + c)
    return bytes(out + b"\x00\xff")


def make_bgeo():
    real = []
    for name in ("sph/damsmall/bgeo/ParticleData_Fluid_5.bgeo", "splashsurf/ParticleData_Fluid_50.bgeo"):
        path = os.path.join(DATA, name)
        if os.path.exists(path):
            with open(path, "rb") as f:
                real.append((os.path.basename(name), gzip.decompress(f.read())))
    seeds = {name.replace(".bgeo", "_prefix40.bgeo"): bgeo_prefix(raw, 40) for name, raw in real}
    seeds["positions_only.bgeo"] = bgeo_generated(8, [])
    seeds["all_types.bgeo"] = bgeo_generated(6, [("id", 1, 1), ("velocity", 3, 5), ("density", 1, 0),
                                                  ("colour", 4, 0), ("kind", 1, 4)])
    seeds["one_point.bgeo"] = bgeo_generated(1, [("density", 1, 0)])
    for name, data in seeds.items():
        put("bgeo", name, data)
        put("bgeo_gzip", name + ".gz", gzip.compress(data, 6))


# --- PLY -----------------------------------------------------------------------------------
def ply_header(encoding, n_vertices, vertex_props, n_faces=None, face_list="list uchar uint vertex_indices"):
    lines = ["ply", "format %s 1.0" % encoding, "comment surfrec seed", "element vertex %d" % n_vertices]
    lines += ["property %s %s" % (t, name) for t, name in vertex_props]
    if n_faces is not None:
        lines += ["element face %d" % n_faces, "property " + face_list]
    return ("\n".join(lines) + "\nend_header\n").encode()


def make_ply():
    pts = points(8)
    faces = [(0, 1, 5), (1, 6, 5), (2, 3, 7, 6)]
    props = [("float", "x"), ("float", "y"), ("float", "z"), ("float", "nx"), ("float", "ny"), ("float", "nz"),
             ("float", "velocity_x"), ("float", "velocity_y"), ("float", "velocity_z"), ("int", "id")]
    # ASCII mesh with normals, a vector attribute, an int attribute, a triangle and a quad.
    body = "".join("%g %g %g 0 0 1 1 2 3 %d\n" % (*p, i) for i, p in enumerate(pts))
    body += "".join("%d %s\n" % (len(f), " ".join(map(str, f))) for f in faces)
    put("ply", "mesh_ascii.ply", ply_header("ascii", len(pts), props, len(faces)) + body.encode())
    # Binary little- and big-endian meshes.
    for encoding, e in (("binary_little_endian", "<"), ("binary_big_endian", ">")):
        out = bytearray(ply_header(encoding, len(pts), props, len(faces)))
        for i, p in enumerate(pts):
            out += struct.pack(e + "9fi", *p, 0, 0, 1, 1, 2, 3, i)
        for f in faces:
            out += struct.pack(e + "B%dI" % len(f), len(f), *f)
        put("ply", "mesh_%s.ply" % encoding, bytes(out))
    # Point clouds in double and mixed integer types.
    out = bytearray(ply_header("binary_little_endian", len(pts), [("double", "x"), ("double", "y"), ("double", "z"),
                                                                   ("uchar", "flag"), ("short", "s")]))
    for i, p in enumerate(pts):
        out += struct.pack("<3dBh", *p, i, -i)
    put("ply", "points_double.ply", bytes(out))
    put("ply", "points_ascii.ply", ply_header("ascii", 3, [("float", "x"), ("float", "y"), ("float", "z")]) +
        b"0 0 0\n1 0 0\n0 1 0\n")


# --- XYZ -----------------------------------------------------------------------------------
def make_xyz():
    put("xyz", "eight.xyz", b"".join(struct.pack("<3f", *p) for p in points(8)))
    put("xyz", "one.xyz", struct.pack("<3f", 1.0, 2.0, 3.0))


# --- VTK legacy ----------------------------------------------------------------------------
def vtk_legacy_binary(n, new_layout=False):
    pts = points(n)
    version = b"5.1" if new_layout else b"4.1"  # VTK reads OFFSETS/CONNECTIVITY only in version 5 files
    out = bytearray(b"# vtk DataFile Version " + version + b"\nSPlisHSPlasH particle data\nBINARY\nDATASET UNSTRUCTURED_GRID\n")
    out += b"POINTS %d float\n" % n + b"".join(struct.pack(">3f", *p) for p in pts) + b"\n"
    if new_layout:
        out += b"CELLS %d %d\nOFFSETS vtktypeint64\n" % (n + 1, n)
        out += b"".join(struct.pack(">q", i) for i in range(n + 1)) + b"\n"
        out += b"CONNECTIVITY vtktypeint64\n" + b"".join(struct.pack(">q", i) for i in range(n)) + b"\n"
    else:
        out += b"CELLS %d %d\n" % (n, 2 * n) + b"".join(struct.pack(">ii", 1, i) for i in range(n)) + b"\n"
    out += b"CELL_TYPES %d\n" % n + b"".join(struct.pack(">i", 1) for _ in range(n)) + b"\n"
    out += b"POINT_DATA %d\nSCALARS id unsigned_int 1\nLOOKUP_TABLE id_table\n" % n
    out += b"".join(struct.pack(">I", i) for i in range(n)) + b"\n"
    out += b"FIELD FieldData 2\nvelocity 3 %d float\n" % n
    out += b"".join(struct.pack(">3f", 0.1, 0.2, 0.3) for _ in range(n)) + b"\n"
    out += b"density 1 %d float\n" % n + b"".join(struct.pack(">f", 1000.0) for _ in range(n)) + b"\n"
    return bytes(out)


def make_vtk_legacy():
    put("vtk_legacy", "splishsplash_layout.vtk", vtk_legacy_binary(12))
    put("vtk_legacy", "offsets_connectivity.vtk", vtk_legacy_binary(6, new_layout=True))
    pts = points(8)
    text = "# vtk DataFile Version 3.0\nmesh\nASCII\nDATASET POLYDATA\nPOINTS 8 float\n"
    text += "".join("%g %g %g\n" % p for p in pts)
    text += "POLYGONS 2 9\n3 0 1 5\n4 2 3 7 6\nTRIANGLE_STRIPS 1 5\n4 0 1 2 3\n"
    text += "POINT_DATA 8\nNORMALS Normals float\n" + "0 0 1\n" * 8
    text += "SCALARS temperature double 1\nLOOKUP_TABLE default\n" + "".join("%d\n" % i for i in range(8))
    text += "VECTORS velocity float\n" + "1 0 0\n" * 8
    put("vtk_legacy", "polydata_ascii.vtk", text)
    text = "# vtk DataFile Version 2.0\nparticles\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 3 double\n"
    text += "0 0 0\n1 0 0\n0 1 0\nCELLS 3 6\n1 0\n1 1\n1 2\nCELL_TYPES 3\n1\n1\n1\n"
    text += "POINT_DATA 3\nFIELD FieldData 1\ndensity 1 3 float\n1000 1001 1002\n"
    put("vtk_legacy", "grid_ascii.vtk", text)
    text = "# vtk DataFile Version 5.1\nmesh\nASCII\nDATASET POLYDATA\nPOINTS 4 float\n0 0 0 1 0 0 0 1 0 1 1 0\n"
    text += "POLYGONS 3 6\nOFFSETS vtktypeint64\n0 3 6\nCONNECTIVITY vtktypeint64\n0 1 2 1 3 2\n"
    put("vtk_legacy", "polydata_v5_ascii.vtk", text)
    real = os.path.join(DATA, "sph", "damsmall", "vtk", "ParticleData_Fluid_1.vtk")
    if os.path.exists(real):  # the real header with its first bytes; rejected as truncated
        with open(real, "rb") as f:
            put("vtk_legacy", "damsmall_head.vtk", f.read(600))


# --- VTK XML -------------------------------------------------------------------------------
def make_vtk_xml():
    for name in ("fluid_250_particles.vtu", "fluid_encoded_250_particles.vtu"):
        path = os.path.join(DATA, "splashsurf", name)
        if os.path.exists(path):
            with open(path, "rb") as f:
                put("vtk_xml", name, f.read())
    pts = points(4)
    xml = ('<?xml version="1.0"?>\n<VTKFile type="UnstructuredGrid" version="0.1" byte_order="LittleEndian">\n'
           '<UnstructuredGrid><Piece NumberOfPoints="4" NumberOfCells="0">\n'
           '<Points><DataArray type="Float32" NumberOfComponents="3" format="ascii">%s</DataArray></Points>\n'
           '<Cells><DataArray type="Int32" Name="connectivity" format="ascii"></DataArray>'
           '<DataArray type="Int32" Name="offsets" format="ascii"></DataArray>'
           '<DataArray type="UInt8" Name="types" format="ascii"></DataArray></Cells>\n'
           '<PointData><DataArray type="Float32" Name="density" format="ascii">1 2 3 4</DataArray>'
           '<DataArray type="Int64" Name="id" format="ascii">0 1 2 3</DataArray></PointData>\n'
           '</Piece></UnstructuredGrid>\n</VTKFile>\n') % " ".join("%g %g %g" % p for p in pts)
    put("vtk_xml", "ascii_grid.vtu", xml)


# --- JSON configuration ----------------------------------------------------------------------
def make_config():
    configs = os.path.join(ROOT, "configs")
    for name in sorted(os.listdir(configs)) if os.path.isdir(configs) else []:
        if name.endswith(".json") and os.path.getsize(os.path.join(configs, name)) < 20000:
            with open(os.path.join(configs, name), "rb") as f:
                put("config", name, f.read())
    put("config", "overrides.json", "#set kernel.type=wendland_c2\n#set cube_size=0.75\n#set postprocess=[]\n"
        + json.dumps({"particle_radius": 0.016, "level_set": "zhu_bridson"}))
    put("config", "minimal.json", "{}")
    put("config", "cluster.json", json.dumps({"cluster": {"partition": "x"}, "comment": "c", "iso_value": 0.5,
                                              "output": {"format": "ply", "binary": False}}))


# --- frame patterns --------------------------------------------------------------------------
def make_frame_pattern():
    names = ["ParticleData_Fluid_%d.bgeo" % k for k in (1, 2, 3, 10, 12, 20)]
    put("frame_pattern", "detected.txt", "\n1:20:2\n" + "\n".join(names) + "\n")
    put("frame_pattern", "pattern.txt", "ParticleData_Fluid_{}.vtk\n5\nParticleData_Fluid_5.vtk\nParticleData_Fluid_005.vtk\n"
        "other.vtk\nParticleData_Fluid_5_surface_0a1b2c3d.vtk\n")
    put("frame_pattern", "open_range.txt", "frame_{}.xyz\n:7\nframe_0001.xyz\nframe_0007.xyz\nframe_12.xyz.tmp-3\n")
    put("frame_pattern", "negative.txt", "\n-9223372036854775807:3:5\nf_1.ply\nf_999999999999999.ply\n")


if __name__ == "__main__":
    make_bgeo()
    make_ply()
    make_xyz()
    make_vtk_legacy()
    make_vtk_xml()
    make_config()
    make_frame_pattern()
    for target in sorted(os.listdir(CORPUS)):
        folder = os.path.join(CORPUS, target)
        files = os.listdir(folder)
        print("%-14s %2d seeds %7d bytes" % (target, len(files), sum(os.path.getsize(os.path.join(folder, f)) for f in files)))
