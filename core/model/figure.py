"""An articulated figure: segments with their meshes, joints and degrees of freedom, in the
figure's own frame (metres; rotation limits in degrees)."""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import CoreError


@dataclass(frozen=True, eq=False)
class Dof:
    """One freedom of a joint.

    Attributes
    ----------
    kind : {'rotation', 'translation'}
    value : float
        Its value at rest: degrees or metres.
    axis : (3,) ndarray
        Unit axis in the figure's frame.
    lower, upper : float
        Limits, degrees or metres.
    """

    kind: str
    value: float
    axis: np.ndarray
    lower: float
    upper: float


@dataclass(frozen=True, eq=False)
class Joint:
    """The joint proximal to a segment.

    Attributes
    ----------
    name : str
    center : (3,) ndarray
        Metres, in the figure's frame at rest.
    dofs : tuple of Dof
        In file order (``rotations`` and ``translations`` select them).
    """

    name: str
    center: np.ndarray
    dofs: tuple = ()

    @property
    def rotations(self):
        return tuple(d for d in self.dofs if d.kind == "rotation")

    @property
    def translations(self):
        return tuple(d for d in self.dofs if d.kind == "translation")


@dataclass(frozen=True, eq=False)
class Segment:
    """One rigid segment of a figure.

    Attributes
    ----------
    index : int
        Its position in ``Figure.segments``.
    name : str
    mesh_file : str
        Its mesh, relative to the figure's file.
    mass : float
        Kilograms (0: from the mesh's volume and a density).
    transforms : tuple of (str, tuple)
        (keyword, values) in file order, placing the mesh in the figure (:meth:`mesh_matrix`).
    parent : int or None
        The parent's index; None for the root.
    children : tuple of int
    joint : Joint or None
        The joint to its parent (the root's: its freedoms relative to the world).
    """

    index: int
    name: str
    mesh_file: str
    mass: float = 0.0
    transforms: tuple = ()
    parent: int = None
    children: tuple = ()
    joint: Joint = None

    def mesh_matrix(self):
        """(4, 4) matrix of the transform list: the first written is applied first."""
        m = np.eye(4)
        for key, values in self.transforms:
            t = np.eye(4)
            if key == "SCALE_XYZ":
                t[:3, :3] = np.diag(values)
            elif key.startswith("TRANSLATE"):
                t[:3, 3] = values if key == "TRANSLATE_XYZ" else np.eye(3)["XYZ".index(key[-1])] * values[0]
            else:
                a = np.radians(values[0])
                i, j = [(1, 2), (2, 0), (0, 1)]["XYZ".index(key[-1])]
                t[i, i] = t[j, j] = np.cos(a)
                t[i, j], t[j, i] = -np.sin(a), np.sin(a)
            m = t @ m
        return m


@dataclass(frozen=True, eq=False)
class Figure:
    """An articulated figure in its rest pose, in metres.

    Attributes
    ----------
    name : str
    segments : tuple of Segment
        In file order; ``segments[i].index == i``.
    path : str
        The file it came from (mesh files are relative to its folder).
    warnings : tuple of str

    Examples
    --------
    >>> root = Segment(0, "Hips", "hips.mesh", children=(1,))
    >>> fig = Figure("two", (root, Segment(1, "Chest", "chest.mesh", parent=0)))
    >>> fig.root.name, [s.name for s in fig.preorder()], fig.segment("Chest").index
    ('Hips', ['Hips', 'Chest'], 1)
    """

    name: str
    segments: tuple
    path: str = ""
    warnings: tuple = ()

    @property
    def root(self):
        return next(s for s in self.segments if s.parent is None)

    def segment(self, key):
        """A segment by index or name."""
        for s in self.segments:
            if s.name == key or (isinstance(key, (int, np.integer)) and s.index == key):
                return s
        raise CoreError(f"figure {self.name!r} has no segment {key!r}")

    def preorder(self):
        """Segments root first, each before its children (children in listed order)."""
        out, stack = [], [self.root.index]
        while stack:
            s = self.segments[stack.pop()]
            out.append(s)
            stack.extend(reversed(s.children))
        return out

    def mesh_path(self, segment):
        return Path(self.path).parent / self.segments[segment].mesh_file if self.path else Path(
            self.segments[segment].mesh_file)


def with_segments(figure, segments, path=None):
    """A copy of a figure with new segments (and path).

    Parameters
    ----------
    figure : Figure
    segments : sequence of Segment
    path : str or Path or None

    Returns
    -------
    Figure
    """
    return Figure(name=figure.name, segments=tuple(segments), path=str(path or figure.path),
                  warnings=figure.warnings)
