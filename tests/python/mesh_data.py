"""Test helpers: a PLY reader (ASCII and binary, either endianness), an icosphere, the
bundled test meshes, and NumPy reference ray casts. Not part of the package."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np

DATA = Path(__file__).resolve().parent.parent / "data"

_PLY_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
    "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}


class PlyError(ValueError):
    """A malformed or truncated PLY file; the message names the file and the place."""


def read_ply(path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (N, 3) float32 and triangles (M, 3) int32 of a PLY file. Polygons with more
    than three corners are fanned into triangles."""
    data = Path(path).read_bytes()
    end = data.find(b"end_header")
    if not data.startswith(b"ply") or end < 0:
        raise PlyError(f"{path}: not a PLY file (no 'ply' magic or no end_header)")
    body = end + len(b"end_header")
    body += 2 if data[body:body + 2] == b"\r\n" else 1
    fmt, elements = None, []
    for lineno, line in enumerate(data[:end].decode("ascii", "replace").splitlines(), 1):
        words = line.split()
        if not words or words[0] in ("ply", "comment", "obj_info"):
            continue
        if words[0] == "format":
            fmt = words[1]
        elif words[0] == "element":
            elements.append((words[1], int(words[2]), []))
        elif words[0] == "property":
            if not elements:
                raise PlyError(f"{path}:{lineno}: property before any element")
            if words[1] == "list":
                elements[-1][2].append((words[4], "list", _PLY_TYPES[words[2]], _PLY_TYPES[words[3]]))
            else:
                elements[-1][2].append((words[2], _PLY_TYPES[words[1]], None, None))
    if fmt not in ("ascii", "binary_little_endian", "binary_big_endian"):
        raise PlyError(f"{path}: unsupported format {fmt!r}")
    if fmt == "ascii":
        return _read_ascii(path, data[body:], elements)
    return _read_binary(path, data, body, elements, "<" if fmt == "binary_little_endian" else ">")


def _assemble(path, verts, faces):
    tris = []
    for f in faces:
        if len(f) < 3:
            raise PlyError(f"{path}: a face with {len(f)} corners")
        tris.extend((f[0], f[k], f[k + 1]) for k in range(1, len(f) - 1))
    return np.ascontiguousarray(verts, np.float32), np.asarray(tris, np.int32).reshape(-1, 3)


def _read_ascii(path, text, elements):
    tokens = text.split()
    pos = 0
    verts, faces = None, []

    def take(k):
        nonlocal pos
        if pos + k > len(tokens):
            raise PlyError(f"{path}: truncated (needed {k} more values at value {pos} of {len(tokens)})")
        out = tokens[pos:pos + k]
        pos += k
        return out

    for name, count, props in elements:
        if name == "vertex":
            if any(p[1] == "list" for p in props):
                raise PlyError(f"{path}: list property in vertex element")
            names = [p[0] for p in props]
            vals = np.asarray(take(count * len(props)), np.float64).reshape(count, len(props))
            verts = vals[:, [names.index("x"), names.index("y"), names.index("z")]]
        else:
            for _ in range(count):
                for pname, kind, _ct, _it in props:
                    if kind == "list":
                        n = int(take(1)[0])
                        vals = [int(v) for v in take(n)]
                        if name == "face" and pname in ("vertex_indices", "vertex_index"):
                            faces.append(vals)
                    else:
                        take(1)
    if verts is None:
        raise PlyError(f"{path}: no vertex element")
    return _assemble(path, verts, faces)


def _read_binary(path, data, pos, elements, endian):
    verts, tris = None, None
    for name, count, props in elements:
        lists = [p for p in props if p[1] == "list"]
        if not lists:
            dt = np.dtype([(p[0], endian + p[1]) for p in props])
            need = dt.itemsize * count
            if pos + need > len(data):
                raise PlyError(f"{path}: truncated in element '{name}' (needs {need} bytes at offset {pos}, "
                               f"file has {len(data)})")
            rec = np.frombuffer(data, dt, count, pos)
            pos += need
            if name == "vertex":
                verts = np.stack([rec["x"], rec["y"], rec["z"]], axis=1)
            continue
        # Fast path: every face is a triangle, so the records have a fixed size.
        fields = []
        for pname, kind, ct, it in props:
            if kind == "list":
                fields += [(pname + "_n", endian + ct), (pname, endian + it, (3,))]
            else:
                fields.append((pname, endian + kind))
        dt = np.dtype(fields)
        need = dt.itemsize * count
        if pos + need > len(data):
            raise PlyError(f"{path}: truncated in element '{name}' (needs {need} bytes at offset {pos}, "
                           f"file has {len(data)})")
        rec = np.frombuffer(data, dt, count, pos)
        if not np.all(rec[lists[0][0] + "_n"] == 3):
            raise PlyError(f"{path}: element '{name}' has non-triangle faces (not supported in binary files)")
        pos += need
        if name == "face":
            tris = np.ascontiguousarray(rec[lists[0][0]], np.int32)
    if verts is None or tris is None:
        raise PlyError(f"{path}: no vertex or face element")
    return np.ascontiguousarray(verts, np.float32), tris


def bunny():
    return read_ply(DATA / "stanford-bunny" / "bun_zipper_res2.ply")


def armadillo(tmp_dir):
    with zipfile.ZipFile(DATA / "stanford-armadillo" / "Armadillo.zip") as z:
        z.extract("Armadillo.ply", tmp_dir)
    return read_ply(Path(tmp_dir) / "Armadillo.ply")


def read_obj(text: str) -> tuple[np.ndarray, np.ndarray]:
    """Positions (N, 3) float64 and triangles (M, 3) int32 of OBJ text: polygons fanned,
    1-based and negative (relative) indices resolved, texture and normal indices ignored."""
    verts: list[list[float]] = []
    faces: list[list[int]] = []
    for line in text.splitlines():
        if line.startswith("v "):
            verts.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("f "):
            ids = []
            for tok in line.split()[1:]:
                i = int(tok.split("/", 1)[0])
                ids.append(i - 1 if i > 0 else len(verts) + i)
            faces.extend([ids[0], ids[k], ids[k + 1]] for k in range(1, len(ids) - 1))
    return np.array(verts), np.array(faces, np.int32)


def _zipped_obj(folder: str, archive: str, member: str) -> tuple[np.ndarray, np.ndarray]:
    with zipfile.ZipFile(DATA / folder / archive) as z:
        return read_obj(z.read(member).decode("utf-8", errors="replace"))


def conference():
    """McGuire's Conference Room (public domain): 331,179 triangles."""
    return _zipped_obj("conference", "conference.zip", "conference.obj")


def lost_empire():
    """McGuire's Lost Empire (CC BY 3.0): quads with relative indices, 224,998 faces."""
    return _zipped_obj("lost-empire", "lost-empire.zip", "lost_empire.obj")


def icosphere(subdivisions: int) -> tuple[np.ndarray, np.ndarray]:
    """Unit icosphere, 20 * 4**s triangles, closed (shared vertex indices), float64 vertices:
    the package's own (the default scene's glass sphere), an input here, not an oracle."""
    from gfxcore._scenes import icosphere as _icosphere

    return _icosphere(subdivisions)


def brute_force(origins, directions, V, F, tnear=0.0, tfar=np.inf):
    """Closest hit by Moller-Trumbore in float64 over every triangle: (t, prim), inf / -1
    on a miss. Independent of gfxcore."""
    o = origins.astype(np.float64)
    d = directions.astype(np.float64)
    v0, v1, v2 = (V[F[:, k]].astype(np.float64) for k in range(3))
    e1, e2 = v1 - v0, v2 - v0
    t_best = np.full(len(o), np.inf)
    p_best = np.full(len(o), -1)
    for i in range(len(o)):
        p = np.cross(d[i], e2)
        det = np.einsum("ij,ij->i", e1, p)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / det
            s = o[i] - v0
            u = np.einsum("ij,ij->i", s, p) * inv
            q = np.cross(s, e1)
            v = (q @ d[i]) * inv
            t = np.einsum("ij,ij->i", e2, q) * inv
        ok = (det != 0) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= tnear) & (t <= tfar)
        if ok.any():
            k = np.flatnonzero(ok)[np.argmin(t[ok])]
            t_best[i], p_best[i] = t[k], k
    return t_best, p_best
