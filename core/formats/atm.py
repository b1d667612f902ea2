"""Articulated Tetrahedral Model figures (docs/FORMATS.md).

Keyword text; ``//`` and ``#`` start comments. Rotations in degrees, translations in metres.
"""

import re
from pathlib import Path

import numpy as np

from ..errors import FormatError
from ..files import read_text

# the figure types this format reads and writes (core.model.figure), re-exported
from ..model.figure import Dof as Dof
from ..model.figure import Figure as Figure
from ..model.figure import Joint as Joint
from ..model.figure import Segment as Segment
from ..model.figure import with_segments as with_segments
from .atomic import atomic_open

TRANSFORMS = {"SCALE_XYZ": 3, "TRANSLATE_X": 1, "TRANSLATE_Y": 1, "TRANSLATE_Z": 1,
              "TRANSLATE_XYZ": 3, "ROTATE_X": 1, "ROTATE_Y": 1, "ROTATE_Z": 1}
SEGMENT_KEYS = {"NAME", "MASS", "PARENT", "JOINT", "DEGREES_OF_FREEDOM", "CHILDREN", "ENDMESH",
                *TRANSFORMS}


class _Cursor:
    def __init__(self, path, text):
        self.path = path
        self.tokens = []
        for number, line in enumerate(text.splitlines(), start=1):
            line = re.split(r"//|#", line, maxsplit=1)[0]
            self.tokens.extend((tok, number) for tok in line.split())
        self.i = 0

    def error(self, expected, at=None):
        at = self.i if at is None else at
        line = self.tokens[at][1] if at < len(self.tokens) else (self.tokens[-1][1] if self.tokens else 1)
        return FormatError(self.path, f"line {line}", expected)

    def peek(self):
        return self.tokens[self.i][0] if self.i < len(self.tokens) else None

    def word(self, what):
        if self.i >= len(self.tokens):
            raise self.error(f"{what}, but the file ends")
        self.i += 1
        return self.tokens[self.i - 1][0]

    def number(self, what, kind=float):
        tok = self.word(what)
        try:
            value = kind(tok)
        except ValueError:
            raise self.error(f"{what} ({'an integer' if kind is int else 'a number'}), got {tok!r}",
                             self.i - 1) from None
        if kind is float and not np.isfinite(value):
            raise self.error(f"{what} as a finite number, got {tok!r}", self.i - 1)
        return value

    def expect(self, keyword):
        at = self.i
        tok = self.word(keyword)
        if tok.upper() != keyword:
            raise self.error(f"{keyword}, got {tok!r}", at)

    def vector(self, what):
        at = self.i
        n = self.number(f"the dimension count of {what}", int)
        if n != 3:
            raise self.error(f"{what} with dimension count 3, got {n}", at)
        return np.array([self.number(f"{what} component") for _ in range(3)])


def _dofs(cur, segment_name):
    at = cur.i
    n_rot = cur.number("the rotational freedom count", int)
    n_tr = cur.number("the translational freedom count", int)
    if not (0 <= n_rot <= 3 and 0 <= n_tr <= 3):
        raise cur.error(f"0 to 3 rotational and 0 to 3 translational freedoms, got {n_rot} {n_tr}", at)
    dofs = []
    for k in range(n_rot + n_tr):
        kind = "rotation" if k < n_rot else "translation"
        if (cur.peek() or "").upper() != "VALUE":
            raise cur.error(f"VALUE of freedom {k + 1} of {n_rot + n_tr} in {segment_name} "
                            "(DEGREES_OF_FREEDOM counts more freedoms than are listed)")
        cur.expect("VALUE")
        value = cur.number("the freedom's value")
        axis_at = cur.i
        axis = cur.vector("the freedom axis")
        biggest = float(np.max(np.abs(axis)))
        if biggest == 0:
            raise cur.error("a non-zero freedom axis", axis_at)
        axis = axis / biggest                      # no overflow squaring an axis written as 1e308
        norm = np.linalg.norm(axis)
        cur.expect("FROM")
        lower = cur.number("the lower limit after FROM")
        cur.expect("TO")
        upper = cur.number("the upper limit after TO")
        if lower > upper:
            raise cur.error(f"FROM <= TO, got FROM {lower} TO {upper}", cur.i - 1)
        dofs.append(Dof(kind, value, axis / norm, lower, upper))
    if (cur.peek() or "").upper() == "VALUE":
        raise cur.error(f"{n_rot + n_tr} freedoms as DEGREES_OF_FREEDOM says; more are listed")
    return tuple(dofs)


def _segment(cur, count):
    at = cur.i
    index = cur.number("the segment index after MESH", int)
    if not 0 <= index < count:
        raise cur.error(f"a segment index from 0 to {count - 1}, got {index}", at)
    info = {"index": index, "mesh_file": cur.word("the mesh file name"), "transforms": [],
            "name": f"Segment{index}"}
    children = None
    while True:
        key_at = cur.i
        key = cur.word("ENDMESH").upper()
        if key == "ENDMESH":
            break
        if key == "NAME":
            info["name"] = cur.word("the segment name")
        elif key == "MASS":
            info["mass"] = cur.number("the mass (kg)")
            if info["mass"] < 0:
                raise cur.error(f"a mass of 0 kg or more, got {info['mass']}", cur.i - 1)
        elif key in TRANSFORMS:
            info["transforms"].append((key, tuple(cur.number(key) for _ in range(TRANSFORMS[key]))))
        elif key == "PARENT":
            parent = cur.number("the parent index", int)
            info["parent"] = None if parent < 0 else parent
        elif key == "JOINT":
            name = cur.word("the joint name")
            info["joint_name"], info["center"] = name, cur.vector("the joint centre")
            info.setdefault("dofs", ())
        elif key == "DEGREES_OF_FREEDOM":
            info["dofs"] = _dofs(cur, info["name"])
        elif key == "CHILDREN":
            n = cur.number("the child count", int)
            if n < 0 or n >= count:
                raise cur.error(f"a child count from 0 to {count - 1}, got {n}", cur.i - 1)
            children = tuple(cur.number("a child index", int) for _ in range(n))
        else:
            raise cur.error(f"a segment keyword ({', '.join(sorted(SEGMENT_KEYS))}), got {key!r}", key_at)
    joint = None
    if "joint_name" in info:
        joint = Joint(info["joint_name"], info["center"], info.get("dofs", ()))
    elif info.get("dofs"):
        raise cur.error(f"a JOINT before DEGREES_OF_FREEDOM in segment {index}", at)
    seg = Segment(index=index, name=info["name"], mesh_file=info["mesh_file"],
                  mass=info.get("mass", 0.0), transforms=tuple(info["transforms"]),
                  parent=info.get("parent"), children=children, joint=joint)
    return seg, cur.tokens[at][1]


def read(path, *, check_meshes=True, allow_outside=False):
    """Read an ATM figure.

    Parameters
    ----------
    path : str or Path
    check_meshes : bool
        Each segment's mesh file must exist.
    allow_outside : bool
        Mesh files may lie outside the ATM file's folder (by default they must lie in it or below).

    Returns
    -------
    Figure
        Joint centres in metres, rotation limits in degrees.

    Raises
    ------
    FormatError
        Naming the file and line: unknown keys, indices, a parent/child tree that does not close,
        limits out of order, missing or outside mesh files.
    """
    path = Path(path)
    text = read_text(path)
    cur = _Cursor(path, text)
    cur.expect("FIGURE")
    name = cur.word("the figure name")
    cur.expect("SEGMENTS")
    at = cur.i
    count = cur.number("the segment count", int)
    if not 1 <= count <= 10000:
        raise cur.error(f"a segment count from 1 to 10000, got {count}", at)
    segments, lines = {}, {}
    while True:
        at = cur.i
        key = cur.word("MESH or ENDFIGURE").upper()
        if key == "ENDFIGURE":
            break
        if key != "MESH":
            raise cur.error(f"MESH or ENDFIGURE, got {key!r}", at)
        seg, line = _segment(cur, count)
        if seg.index in segments:
            raise FormatError(path, f"line {line}", f"a new segment index; {seg.index} is used twice")
        segments[seg.index], lines[seg.index] = seg, line
    if cur.peek() is not None:
        raise cur.error(f"nothing after ENDFIGURE, got {cur.peek()!r}")
    if len(segments) != count:
        raise FormatError(path, f"line {cur.tokens[-1][1]}",
                          f"{count} segments as SEGMENTS says, found {len(segments)}")
    figure = Figure(name=name, segments=_link(path, segments, lines), path=str(path))
    if check_meshes:
        _check_meshes(path, figure, lines, allow_outside)
    return figure


def _link(path, segments, lines):
    """Fill children from parents, check agreement, one root, no cycles."""
    n = len(segments)
    for i, s in segments.items():
        if s.parent is not None and not (0 <= s.parent < n) or s.parent == i:
            raise FormatError(path, f"line {lines[i]}", f"a PARENT index from 0 to {n - 1} other than "
                                                        f"the segment itself, got {s.parent}")
    roots = [i for i, s in segments.items() if s.parent is None]
    if len(roots) != 1:
        raise FormatError(path, f"line {lines[roots[1] if roots else 0]}",
                          f"exactly one root segment (no PARENT), found {len(roots)}")
    derived = {i: [] for i in segments}
    for i in sorted(segments):
        if segments[i].parent is not None:
            derived[segments[i].parent].append(i)
    out = []
    for i in sorted(segments):
        s = segments[i]
        if s.children is not None and sorted(s.children) != derived[i]:
            raise FormatError(path, f"line {lines[i]}",
                              f"CHILDREN of segment {i} to match the segments naming it as PARENT "
                              f"{derived[i]}, got {list(s.children)}")
        children = s.children if s.children is not None else tuple(derived[i])
        out.append(Segment(index=i, name=s.name, mesh_file=s.mesh_file, mass=s.mass,
                           transforms=s.transforms, parent=s.parent, children=children, joint=s.joint))
    for i in range(n):
        seen, j = set(), i
        while j is not None:
            if j in seen:
                raise FormatError(path, f"line {lines[i]}", f"a tree of segments; PARENT links from "
                                                            f"segment {i} form a cycle")
            seen.add(j)
            j = out[j].parent
    return tuple(out)


def _check_meshes(path, figure, lines, allow_outside):
    folder = path.parent.resolve()
    for s in figure.segments:
        target = (folder / s.mesh_file).resolve()
        if not allow_outside and folder not in target.parents and target != folder:
            raise FormatError(path, f"line {lines[s.index]}",
                              f"a mesh file inside {folder}; {s.mesh_file!r} points outside it")
        if not target.is_file():
            raise FormatError(path, f"line {lines[s.index]}", f"an existing mesh file; {target} is missing")


def _fmt(x):
    return f"{float(x):.9g}"


def _vec(v):
    return "3 " + " ".join(_fmt(x) for x in v)


def dumps(figure):
    """ATM text of a figure (what :func:`write` writes).

    Parameters
    ----------
    figure : Figure

    Returns
    -------
    str
    """
    lines = [f"FIGURE {figure.name}", f"SEGMENTS {len(figure.segments)}"]
    for s in figure.segments:
        lines += [f"MESH {s.index} {s.mesh_file}", f"NAME {s.name}", f"MASS {_fmt(s.mass)}"]
        lines += [f"{key} " + " ".join(_fmt(v) for v in values) for key, values in s.transforms]
        lines.append(f"PARENT {-1 if s.parent is None else s.parent}")
        if s.joint is not None:
            lines += [f"JOINT {s.joint.name}", f"  {_vec(s.joint.center)}"]
            rot, tr = len(s.joint.rotations), len(s.joint.translations)
            lines.append(f"DEGREES_OF_FREEDOM {rot} {tr}")
            for d in s.joint.rotations + s.joint.translations:
                lines += [f"  VALUE {_fmt(d.value)}", f"  {_vec(d.axis)}",
                          f"  FROM {_fmt(d.lower)} TO {_fmt(d.upper)}"]
        lines.append(f"CHILDREN {len(s.children)}")
        lines += [f"  {c} // {figure.segments[c].name}" for c in s.children]
        lines.append("ENDMESH")
    lines.append("ENDFIGURE")
    return "\n".join(lines) + "\n"


def write(path, figure):
    """Write a figure as ATM text, atomically.

    Parameters
    ----------
    path : str or Path
    figure : Figure

    Raises
    ------
    WriteError
        When the file cannot be written (an old file of that name is kept).
    """
    with atomic_open(path, "w", encoding="utf-8") as fh:
        fh.write(dumps(figure))
