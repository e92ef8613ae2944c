#!/usr/bin/env python3
"""Compares pairs of binary little-endian PLY meshes written by surfrec (lib/src/io/ply_format.cpp).

    compare_ply.py DIR_A DIR_B [--tol 1e-6]

Every *.ply in DIR_A must have a partner of the same name in DIR_B (and the other way round). A pair
matches when the vertex and triangle counts are equal and every vertex position agrees within the
tolerance (absolute, per coordinate). Prints one line per pair and a summary; exit code 1 on any
difference or unreadable file. Standard library only.
"""
import argparse
import struct
import sys
from pathlib import Path

PLY_TYPES = {
    "char": "b", "int8": "b", "uchar": "B", "uint8": "B",
    "short": "h", "int16": "h", "ushort": "H", "uint16": "H",
    "int": "i", "int32": "i", "uint": "I", "uint32": "I",
    "float": "f", "float32": "f", "double": "d", "float64": "d",
}


def read_ply(path):
    """Returns (positions as a flat tuple x0 y0 z0 x1 ..., triangles as a flat tuple, vertex count)."""
    data = path.read_bytes()
    end = data.find(b"end_header\n")
    if not data.startswith(b"ply\n") or end < 0:
        raise ValueError("not a PLY file")
    header = data[:end].decode("ascii").splitlines()
    body = data[end + len(b"end_header\n"):]
    if "format binary_little_endian 1.0" not in header:
        raise ValueError("not binary_little_endian PLY")
    elements = []  # [name, count, [(kind, ...)]]
    for line in header:
        words = line.split()
        if not words:
            continue
        if words[0] == "element":
            elements.append([words[1], int(words[2]), []])
        elif words[0] == "property":
            if words[1] == "list":
                elements[-1][2].append(("list", PLY_TYPES[words[2]], PLY_TYPES[words[3]], words[4]))
            else:
                elements[-1][2].append(("scalar", PLY_TYPES[words[1]], words[2]))
    offset = 0
    positions, triangles, vertex_count = (), (), 0
    for name, count, props in elements:
        if name == "vertex":
            if any(p[0] == "list" for p in props):
                raise ValueError("list property in vertex element")
            fmt = "<" + "".join(p[1] for p in props)
            names = [p[2] for p in props]
            xyz = [names.index(c) for c in ("x", "y", "z")]
            size = struct.calcsize(fmt)
            pos = []
            for values in struct.iter_unpack(fmt, body[offset:offset + size * count]):
                pos.extend(values[k] for k in xyz)
            if len(pos) != 3 * count:
                raise ValueError("truncated vertex data")
            offset += size * count
            positions, vertex_count = tuple(pos), count
        elif name == "face":
            if len(props) != 1 or props[0][0] != "list":
                raise ValueError("unexpected face properties")
            count_fmt, index_fmt = "<" + props[0][1], props[0][2]
            count_size = struct.calcsize(count_fmt)
            tri = []
            for _ in range(count):
                (n,) = struct.unpack_from(count_fmt, body, offset)
                offset += count_size
                idx = struct.unpack_from("<%d%s" % (n, index_fmt), body, offset)
                offset += struct.calcsize("<%d%s" % (n, index_fmt))
                if n != 3:
                    raise ValueError("face with %d vertices" % n)
                tri.extend(idx)
            triangles = tuple(tri)
        else:
            raise ValueError("unexpected element " + name)
    if offset != len(body):
        raise ValueError("%d bytes after the last element" % (len(body) - offset))
    return positions, triangles, vertex_count


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("dir_a")
    parser.add_argument("dir_b")
    parser.add_argument("--tol", type=float, default=1e-6)
    args = parser.parse_args()
    a_dir, b_dir = Path(args.dir_a), Path(args.dir_b)
    names = sorted({p.name for p in a_dir.glob("*.ply")} | {p.name for p in b_dir.glob("*.ply")})
    if not names:
        print("compare_ply: no .ply files in %s or %s" % (a_dir, b_dir))
        return 1
    bad = 0
    worst = 0.0
    for name in names:
        try:
            pa, ta, va = read_ply(a_dir / name)
            pb, tb, vb = read_ply(b_dir / name)
        except (OSError, ValueError, KeyError, struct.error) as e:
            print("DIFF  %s: %s" % (name, e))
            bad += 1
            continue
        problems = []
        if va != vb:
            problems.append("vertices %d vs %d" % (va, vb))
        if len(ta) != len(tb):
            problems.append("triangles %d vs %d" % (len(ta) // 3, len(tb) // 3))
        dmax = 0.0
        if va == vb:
            dmax = max((abs(x - y) for x, y in zip(pa, pb)), default=0.0)
            if dmax > args.tol:
                problems.append("max position difference %.3g > %g" % (dmax, args.tol))
            worst = max(worst, dmax)
        if problems:
            print("DIFF  %s: %s" % (name, "; ".join(problems)))
            bad += 1
        else:
            same_faces = "identical" if ta == tb else "differently indexed"
            print("same  %s: %d vertices, %d triangles, max |dx| %.3g, faces %s"
                  % (name, va, len(ta) // 3, dmax, same_faces))
    print("compare_ply: %d of %d mesh pairs identical (tolerance %g, largest position difference %.3g)"
          % (len(names) - bad, len(names), args.tol, worst))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
