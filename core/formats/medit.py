"""MEDIT meshes: ASCII ``.mesh`` and binary ``.meshb`` (docs/FORMATS.md).

Indices are 1-based in files and 0-based in :class:`Mesh`; a neighbour of 0 ("none") is -1.
"""

import re
from pathlib import Path

import numpy as np

from ..errors import FormatError
from ..files import read_bytes
from .atomic import atomic_open, write_bytes
from .medit_mesh import ARRAY_FIELDS as ARRAY_FIELDS  # the mesh this format reads and writes, re-exported
from .medit_mesh import ELEMENTS, INDEX_LISTS, KEYWORD_NAMES, LINKS, SKIPPED, VECTORS, assemble
from .medit_mesh import Mesh as Mesh


class _Tokens:
    """Whitespace tokens of a comment-free text, with line numbers computed only for errors."""

    def __init__(self, path, text):
        self.path = path
        self.text = re.sub(r"#[^\n]*", "", text)
        self.items = self.text.split()

    def line_of(self, index):
        counts = np.cumsum([len(line.split()) for line in self.text.split("\n")])
        return int(np.searchsorted(counts, index, side="right")) + 1

    def error(self, index, expected):
        return FormatError(self.path, f"line {self.line_of(index)}", expected)

    def integer(self, index, what):
        if index >= len(self.items):
            raise self.error(len(self.items), f"{what}, but the file ends")
        try:
            return int(self.items[index])
        except ValueError:
            raise self.error(index, f"{what} (an integer), got {self.items[index]!r}") from None

    def block(self, index, count, width, keyword, integer):
        need = count * width
        if count < 0:
            raise self.error(index, f"a record count of 0 or more after {keyword}, got {count}")
        if index + need > len(self.items):
            raise self.error(index, f"{keyword}: {count} records of {width} numbers need {need} "
                                    f"numbers; {len(self.items) - index} remain in the file")
        chunk = self.items[index:index + need]
        try:
            arr = np.array(chunk, dtype=np.int64 if integer else np.float64)
        except ValueError:
            arr = np.array(chunk, dtype=object)
            for k, tok in enumerate(chunk):
                try:
                    (int if integer else float)(tok)
                except ValueError:
                    kind = "an integer" if integer else "a number"
                    raise self.error(index + k, f"{keyword} record: {kind}, got {tok!r}") from None
        return arr.reshape(count, width)


def _is_keyword(tok):
    return tok[:1].isalpha()


def read(path):
    """Read a MEDIT mesh (``.mesh`` text or ``.meshb`` binary).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    Mesh
        Indices 0-based; what was renumbered or skipped in ``Mesh.warnings``.

    Raises
    ------
    FormatError
        Naming the file and keyword or byte: unknown layouts, counts the file cannot hold,
        indices out of range, vertices that are not finite."""
    path = Path(path)
    data = read_bytes(path)
    with np.errstate(invalid="ignore", over="ignore"):
        if path.suffix.lower() == ".meshb" or data[:4] in (b"\x00\x00\x00\x01", b"\x01\x00\x00\x00"):
            from . import medit_binary
            mesh = medit_binary.parse(path, data)
        else:
            mesh = _parse_text(path, data.decode("latin-1"))
    _check_indices(path, mesh)
    bad = np.flatnonzero(~np.isfinite(mesh.vertices).all(axis=1)) if mesh.vertices.size else ()
    if len(bad):
        raise FormatError(path, f"Vertices record {int(bad[0]) + 1}",
                          f"finite coordinates, got {' '.join(str(x) for x in mesh.vertices[bad[0]])}")
    return mesh


def _parse_text(path, text):
    tok = _Tokens(path, text)
    items, n = tok.items, len(tok.items)
    values, warnings = {}, []
    version, dim, i, ended = None, None, 0, False
    while i < n:
        word = items[i]
        key = word.lower()
        if not _is_keyword(word):
            raise tok.error(i, f"a keyword, got {word!r}")
        if key == "end":
            ended = True
            break
        if key == "meshversionformatted":
            version = tok.integer(i + 1, "the version after MeshVersionFormatted")
            if version not in (1, 2, 3, 4):
                raise tok.error(i + 1, f"MeshVersionFormatted 1 to 4, got {version}")
            i += 2
            continue
        if key == "dimension":
            dim = tok.integer(i + 1, "the dimension after Dimension")
            if dim not in (2, 3):
                raise tok.error(i + 1, f"Dimension 2 or 3, got {dim}")
            i += 2
            continue
        if version is None or dim is None:
            raise tok.error(i, f"MeshVersionFormatted and Dimension before {word}")
        count = tok.integer(i + 1, f"the record count after {word}")
        start = i + 2
        if key == "vertices":
            rec = tok.block(start, count, dim + 1, word, False)
            values["vertices"], values["vertex_refs"] = rec[:, :dim], rec[:, dim].astype(np.int64)
            width = dim + 1
        elif key in ELEMENTS:
            attr, k = ELEMENTS[key]
            rec = tok.block(start, count, k + 1, word, True)
            values[attr], values[attr + "_refs"] = rec[:, :k] - 1, rec[:, k]
            width = k + 1
        elif key in INDEX_LISTS:
            values[INDEX_LISTS[key][0]] = tok.block(start, count, 1, word, True)[:, 0] - 1
            width = 1
        elif key in VECTORS:
            values[VECTORS[key]] = tok.block(start, count, dim, word, False)
            width = dim
        elif key in LINKS:
            attr, cols = LINKS[key]
            values[attr] = tok.block(start, count, len(cols), word, True) - 1
            width = len(cols)
        elif key == "colors":
            p = tok.integer(start, "the component count (3 or 4) after the Colors count")
            if p not in (3, 4):
                raise tok.error(start, f"3 or 4 colour components, got {p}")
            start += 1
            values["colors"] = tok.block(start, count, p, word, False)
            width = p
        else:
            width = SKIPPED.get(key) or _inferred_width(items, start, count)
            if width is None:
                raise tok.error(i, f"a known keyword; {word!r} is unknown and its record length "
                                   "cannot be told")
            tok.block(start, count, width, word, False)
            warnings.append(f"line {tok.line_of(i)}: unknown keyword {word!r} "
                            f"({count} records of {width}) skipped")
        i = start + count * width
    if not ended:
        warnings.append("the mesh has no End keyword")
    if version is None or dim is None:
        raise tok.error(0, "a mesh starting with MeshVersionFormatted and Dimension")
    return assemble(values, version, dim, warnings)


def _inferred_width(items, start, count):
    """Record length of an unknown field: the numbers up to the next keyword, if they divide."""
    end = start
    while end < len(items) and not _is_keyword(items[end]):
        end += 1
    total = end - start
    if count > 0 and total % count == 0 and total // count > 0:
        return total // count
    if count == 0 and total == 0:
        return 1
    return None


def _check_indices(path, mesh):
    """Every index within its target's count (the file's 1-based numbers in the message)."""
    def check(attr, column, target, keyword):
        arr = getattr(mesh, attr)
        col = arr if arr.ndim == 1 else arr[:, column]
        if col.size == 0:
            return
        optional = target.endswith("?")
        target = target.rstrip("?")
        if target in ("face3", "face4"):
            upper = int(target[-1])
        else:
            upper = mesh.count(target)
        low = -1 if optional else 0
        bad = np.flatnonzero((col < low) | (col >= upper))
        if bad.size:
            k = int(bad[0])
            raise FormatError(path, f"{keyword} record {k + 1}",
                              f"an index from {low + 1} to {upper} ({target}), got {int(col[k]) + 1}")

    for attr, k in {v[0]: v[1] for v in ELEMENTS.values()}.items():
        for c in range(k):
            check(attr, c, "vertices", KEYWORD_NAMES[attr])
    for attr, target in INDEX_LISTS.values():
        check(attr, 0, target, KEYWORD_NAMES[attr])
    for attr, cols in LINKS.values():
        for c, target in enumerate(cols):
            check(attr, c, target, KEYWORD_NAMES[attr])


def _format_block(arr, floats, precision):
    if not len(arr):
        return ""
    if floats:
        fmt = repr if precision > 9 else (lambda v: f"{v:.9g}")
        return "\n".join(" ".join(fmt(v) for v in row) for row in arr.tolist()) + "\n"
    return "\n".join(" ".join(map(str, row)) for row in arr.tolist()) + "\n"


def _records(mesh):
    """(keyword, records array in file numbering, has floats, extra header) per non-empty field."""
    out = []
    if len(mesh.vertices):
        out.append(("Vertices", np.column_stack([mesh.vertices, mesh.vertex_refs]), True, ""))
    for attr in ("edges", "triangles", "quadrilaterals", "tetrahedra", "hexahedra"):
        arr = getattr(mesh, attr)
        if len(arr):
            out.append((KEYWORD_NAMES[attr], np.column_stack([arr + 1, getattr(mesh, attr + "_refs")]),
                        False, ""))
    for attr, _ in INDEX_LISTS.values():
        if len(getattr(mesh, attr)):
            out.append((KEYWORD_NAMES[attr], (getattr(mesh, attr) + 1)[:, None], False, ""))
    for attr in ("normals", "tangents"):
        if len(getattr(mesh, attr)):
            out.append((KEYWORD_NAMES[attr], getattr(mesh, attr), True, ""))
    if len(mesh.colors):
        out.append(("Colors", mesh.colors, True, f" {mesh.colors.shape[1]}"))
    for attr, _ in LINKS.values():
        if len(getattr(mesh, attr)):
            out.append((KEYWORD_NAMES[attr], getattr(mesh, attr) + 1, False, ""))
    return out


def write(path, mesh, binary=None):
    """Write a mesh atomically: binary ``.meshb`` when the suffix says so (or ``binary``).

    Parameters
    ----------
    path : str or Path
    mesh : Mesh
    binary : bool or None
        None: by the suffix.

    Raises
    ------
    WriteError
        When the file cannot be written (an old file of that name is kept).
    """
    path = Path(path)
    if binary or (binary is None and path.suffix.lower() == ".meshb"):
        from . import medit_binary
        write_bytes(path, medit_binary.encode(mesh))
        return
    precision = 9 if mesh.version == 1 else 17
    with atomic_open(path, "w", encoding="utf-8") as fh:
        fh.write(f"MeshVersionFormatted {mesh.version}\n\nDimension {mesh.dimension}\n\n")
        for keyword, arr, floats, extra in _records(mesh):
            fh.write(f"{keyword}\n{len(arr)}{extra}\n")
            if floats and keyword == "Vertices":
                coords = _format_block(arr[:, :-1], True, precision).splitlines()
                refs = arr[:, -1].astype(np.int64).tolist()
                fh.write("".join(f"{c} {r}\n" for c, r in zip(coords, refs)))
            else:
                fh.write(_format_block(arr, floats, precision))
            fh.write("\n")
        fh.write("End\n")
