"""Binary MEDIT meshes (``.meshb``, libMeshb layout): the keywords ``core.formats.medit_mesh`` lists.

A file is an int32 byte-order code (1), an int32 version (1: float32; 2: float64; 3: 64-bit
positions; 4: 64-bit integers too), then keyword records: code, position of the next keyword,
count, data.
"""

import numpy as np

from ..errors import FormatError
from .medit_mesh import assemble

END = 54
DIMENSION = 3
# code: (attribute, layout); layout 'vertex' = dim floats + ref, 'elem:k' = k indices + ref,
# 'index' = one index, 'vector' = dim floats, 'link:n' = n indices.
CODES = {
    4: ("vertices", "vertex"), 5: ("edges", "elem:2"), 6: ("triangles", "elem:3"),
    7: ("quadrilaterals", "elem:4"), 8: ("tetrahedra", "elem:4"), 10: ("hexahedra", "elem:8"),
    13: ("corners", "index"), 14: ("ridges", "index"), 15: ("required_vertices", "index"),
    16: ("required_edges", "index"), 17: ("required_triangles", "index"),
    18: ("required_quadrilaterals", "index"), 19: ("tangent_at_edges", "link:3"),
    20: ("normal_at_vertices", "link:2"), 21: ("normal_at_triangle_vertices", "link:3"),
    22: ("normal_at_quadrilateral_vertices", "link:3"), 59: ("tangents", "vector"),
    60: ("normals", "vector"), 61: ("tangent_at_vertices", "link:2"),
}
ATTR_CODES = {attr: (code, layout) for code, (attr, layout) in CODES.items()}


def _types(order, version):
    flt = np.dtype(order + ("f4" if version == 1 else "f8"))
    idx = np.dtype(order + ("i8" if version >= 4 else "i4"))
    pos = np.dtype(order + ("i8" if version >= 3 else "i4"))
    return flt, idx, pos


def _record_dtype(layout, dim, flt, idx):
    kind, _, n = layout.partition(":")
    if kind == "vertex":
        return np.dtype([("f", flt, (dim,)), ("i", idx, (1,))])
    if kind == "vector":
        return np.dtype([("f", flt, (dim,))])
    width = {"elem": int(n or 0) + 1, "index": 1, "link": int(n or 0)}[kind]
    return np.dtype([("i", idx, (width,))])


def parse(path, data):
    """A binary MEDIT mesh from its bytes.

    Parameters
    ----------
    path : str or Path
        Named in messages.
    data : bytes

    Returns
    -------
    Mesh

    Raises
    ------
    FormatError
        Naming the file and byte: an unknown byte order or version, a keyword whose count the
        file cannot hold, a chain that does not move forward.
    """
    if len(data) < 8:
        raise FormatError(path, "byte 0", "a binary MEDIT header of 8 bytes")
    if int.from_bytes(data[:4], "little") == 1:
        order = "<"
    elif int.from_bytes(data[:4], "big") == 1:
        order = ">"
    else:
        raise FormatError(path, "byte 0", "the byte-order code 1 of a .meshb file")
    version = int(np.frombuffer(data, order + "i4", 1, 4)[0])
    if version not in (1, 2, 3, 4):
        raise FormatError(path, "byte 4", f"a .meshb version from 1 to 4, got {version}")
    flt, idx, pos_t = _types(order, version)
    values, warnings, dim, at = {}, [], 3, 8

    def take(dtype, count, offset, what):
        end = offset + dtype.itemsize * count
        if count < 0 or end > len(data):
            raise FormatError(path, f"byte {offset}", f"{what}: {count} x {dtype.itemsize} bytes; "
                                                      f"the file ends at byte {len(data)}")
        return np.frombuffer(data, dtype, count, offset), end

    while at < len(data):
        (code,), at = take(np.dtype(order + "i4"), 1, at, "a keyword code")
        code = int(code)
        if code == END:
            break
        (nxt,), at = take(pos_t, 1, at, "the next keyword's position")
        nxt = int(nxt)
        if code == DIMENSION:
            (dim,), at = take(np.dtype(order + "i4"), 1, at, "the dimension")
            dim = int(dim)
            if dim not in (2, 3):
                raise FormatError(path, f"byte {at - 4}", f"dimension 2 or 3, got {dim}")
        elif code in CODES:
            attr, layout = CODES[code]
            (count,), at = take(idx, 1, at, f"the record count of {attr}")
            rec, at = take(_record_dtype(layout, dim, flt, idx), int(count), at, attr)
            if layout == "vertex":
                values["vertices"] = rec["f"].astype(np.float64)
                values["vertex_refs"] = rec["i"][:, 0].astype(np.int64)
            elif layout == "vector":
                values[attr] = rec["f"].astype(np.float64)
            else:
                ints = rec["i"].astype(np.int64)
                if layout.startswith("elem"):
                    values[attr], values[attr + "_refs"] = ints[:, :-1] - 1, ints[:, -1]
                elif layout == "index":
                    values[attr] = ints[:, 0] - 1
                else:
                    values[attr] = ints - 1
        else:
            warnings.append(f"byte {at - 4}: keyword code {code} skipped")
        if nxt == 0:
            break
        if nxt <= at - (pos_t.itemsize + 4) or nxt > len(data):
            raise FormatError(path, f"byte {at}", f"a next-keyword position after this keyword and "
                                                  f"inside the file, got {nxt}")
        at = nxt
    return assemble(values, version, dim, warnings)


def encode(mesh):
    """Little-endian ``.meshb`` bytes of a mesh (version 2: float64, 32-bit integers).

    Parameters
    ----------
    mesh : Mesh

    Returns
    -------
    bytes
    """
    order, version = "<", 2
    flt, idx, pos_t = _types(order, version)
    out = bytearray(np.array([1, version], "<i4").tobytes())

    def keyword(code, body):
        start = len(out)
        nxt = start + 4 + pos_t.itemsize + len(body)
        out.extend(np.array([code], "<i4").tobytes() + np.array([nxt], pos_t).tobytes() + body)

    keyword(DIMENSION, np.array([mesh.dimension], "<i4").tobytes())
    for attr, (code, layout) in ATTR_CODES.items():
        arr = getattr(mesh, attr)
        if not len(arr):
            continue
        rec = np.zeros(len(arr), _record_dtype(layout, mesh.dimension, flt, idx))
        if layout == "vertex":
            rec["f"], rec["i"][:, 0] = arr, mesh.vertex_refs
        elif layout == "vector":
            rec["f"] = arr
        elif layout.startswith("elem"):
            rec["i"] = np.column_stack([arr + 1, getattr(mesh, attr + "_refs")])
        elif layout == "index":
            rec["i"][:, 0] = arr + 1
        else:
            rec["i"] = arr + 1
        keyword(code, np.array([len(arr)], idx).tobytes() + rec.tobytes())
    out.extend(np.array([END, 0], "<i4").tobytes())
    return bytes(out)
