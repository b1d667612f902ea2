"""PLY surfaces (docs/FORMATS.md), read through trimesh after checking the header's element
counts against the bytes that follow."""

from pathlib import Path

import numpy as np

from ..errors import CoreError, FormatError
from ..files import read_bytes


def read(path):
    """Read a PLY surface through trimesh (textures are not loaded: they would need Pillow and add
    nothing to a segment's shape).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    (ndarray, ndarray, bool)
        vertices (V, 3), triangles (T, 3) int64 and whether the surface is watertight.

    Raises
    ------
    FormatError
        Naming the file: a header whose counts the file cannot hold, no triangle faces, face
        indices out of range, anything trimesh cannot parse.
    CoreError
        When the file cannot be read.
    """
    import trimesh
    from trimesh.exchange.ply import load_ply
    check_header(path)
    try:
        # a damaged file's NaN in an integer field warns as trimesh casts it; the checks below refuse it
        with open(path, "rb") as fh, np.errstate(invalid="ignore", over="ignore"):
            kwargs = load_ply(fh, resolver=None, fix_texture=False, skip_materials=True)
        faces = np.asarray(kwargs.get("faces", np.zeros((0, 3))), dtype=np.int64)
        vertices = np.asarray(kwargs["vertices"], dtype=np.float64)
    except OSError as exc:
        raise CoreError(f"{path}: cannot read: {exc.strerror or exc}") from None
    except (ValueError, KeyError, IndexError, TypeError, AttributeError, UnicodeDecodeError,
            OverflowError, UnboundLocalError) as exc:   # trimesh leaves a local unset on some headers
        raise FormatError(path, "PLY", f"a PLY surface ({type(exc).__name__}: {exc})") from None
    if faces.ndim != 2 or faces.shape[1] != 3 or len(faces) == 0:
        raise FormatError(path, "PLY", "a PLY file with triangle faces")
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise FormatError(path, "PLY", f"face indices from 0 to {len(vertices) - 1}")
    if vertices.ndim != 2 or vertices.shape[1] != 3 or not np.isfinite(vertices).all():
        raise FormatError(path, "PLY", "vertices of three finite coordinates")
    closed = trimesh.Trimesh(vertices, faces, process=False).is_watertight
    return vertices, faces, bool(closed)


SIZES = {"char": 1, "uchar": 1, "int8": 1, "uint8": 1, "short": 2, "ushort": 2, "int16": 2,
             "uint16": 2, "int": 4, "uint": 4, "int32": 4, "uint32": 4, "float": 4, "float32": 4,
             "double": 8, "float64": 8}


def check_header(path):
    """Check a PLY header's element counts against the bytes that follow, before any reader
    allocates by them (binary: count times the smallest record; ASCII: 2 bytes per number).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    None

    Raises
    ------
    FormatError
        For a missing header, a count that is not a non-negative number, or counts the file cannot
        hold.
    """
    path = Path(path)
    data = read_bytes(path)
    end = data.find(b"end_header")
    if not data.startswith(b"ply") or end < 0:
        raise FormatError(path, "byte 0", "a PLY header: 'ply' ... 'end_header'")
    body = len(data) - end - len(b"end_header")
    binary = b"binary" in data[:end]
    need = 0
    elements = []
    for line in data[:end].decode("latin-1").splitlines():
        words = line.split()
        if words[:1] == ["element"] and len(words) == 3:
            try:
                count = int(words[2])
            except ValueError:
                raise FormatError(path, "header", f"an element count, got {words[2]!r}") from None
            if count < 0:
                raise FormatError(path, "header", f"a non-negative count for {words[1]}, got {count}")
            elements.append([words[1], count, 0])
        elif words[:1] == ["property"] and elements:
            if len(words) >= 5 and words[1] == "list":
                elements[-1][2] += SIZES.get(words[2], 1)      # at least the list's length field
            elif len(words) >= 3:
                elements[-1][2] += SIZES.get(words[1], 1)
    for _name, count, size in elements:
        need += count * (size if binary else 2 * max(size and 1, 1))
    if need > body:
        raise FormatError(path, "header", f"element counts the file can hold: they need at least {need} "
                                          f"bytes, {body} follow the header")
