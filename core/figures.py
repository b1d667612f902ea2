"""Figures ready to build: the figure file (or one mesh), each segment's surface and mass
properties (``core.bones`` lays out their bones).

Everything here is numpy; ``blender/figure.py`` turns it into an armature and meshes.
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import CoreError, FormatError
from .formats import atm, medit, ply
from .maths import geometry

MESH_SUFFIXES = (".mesh", ".meshb")
SURFACE_SUFFIXES = (".ply",)
DEFAULT_DENSITY = 1000.0  # kg/m^3, water: for one-segment figures that state no mass


@dataclass(eq=False)
class SegmentGeometry:
    """A segment's shape in figure coordinates (its transform list applied).

    Attributes
    ----------
    vertices : (V, 3) ndarray
        Metres: every mesh vertex, interior ones included, in file order.
    triangles : (T, 3) ndarray
        The outward surface drawn in Blender.
    mesh : Mesh or None
        The MEDIT mesh as read (None for PLY).
    props : MassProperties or None
    warnings : list of str
    """

    vertices: np.ndarray
    triangles: np.ndarray
    mesh: object
    props: object
    warnings: list


def one_segment_figure(path):
    """A figure with one segment whose mesh is a single file.

    Parameters
    ----------
    path : str or Path
        A .mesh, .meshb or .ply file.

    Returns
    -------
    Figure
    """
    path = Path(path)
    seg = atm.Segment(index=0, name=path.stem, mesh_file=path.name, mass=0.0, children=())
    return atm.Figure(name=path.stem, segments=(seg,), path=str(path.parent / f"{path.stem}.atm"))


def load(path):
    """A figure from an ATM file, or from one mesh or PLY file as a one-segment figure.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    Figure

    Raises
    ------
    CoreError
        For a missing file or another suffix.
    FormatError
        As :func:`core.formats.atm.read` raises for a malformed ATM file.
    """
    suffix = Path(path).suffix.lower()
    if suffix == ".atm":
        return atm.read(path)
    if suffix in MESH_SUFFIXES + SURFACE_SUFFIXES:
        if not Path(path).is_file():
            raise CoreError(f"{path}: cannot read: no such file")
        return one_segment_figure(path)
    raise CoreError(f"{path}: a figure is an .atm, .mesh, .meshb or .ply file")


def segment_geometry(figure, segment):
    """A segment's shape in figure coordinates (its transform list applied).

    Parameters
    ----------
    figure : Figure
    segment : int
        The segment's index.

    Returns
    -------
    SegmentGeometry

    Raises
    ------
    FormatError
        For a mesh that is not 3-D or cannot be read (naming its file).
    """
    seg = figure.segments[segment]
    path = figure.mesh_path(segment)
    warnings, mesh = [], None
    if path.suffix.lower() in SURFACE_SUFFIXES:
        vertices, triangles, closed = ply.read(path)
    else:
        mesh = medit.read(path)
        warnings += [f"{path.name}: {w}" for w in mesh.warnings]
        if mesh.dimension != 3:
            raise FormatError(path, "Dimension", "a 3-D mesh for a figure segment")
        vertices = mesh.vertices
        if len(mesh.tetrahedra):
            triangles, notes = geometry.surface(vertices, mesh.tetrahedra, mesh.neighbor_at_tetrahedron_faces)
            warnings += [f"{path.name}: {w}" for w in notes]
            closed = True
        else:
            triangles = mesh.triangles
            if len(mesh.quadrilaterals):
                q = mesh.quadrilaterals
                triangles = np.concatenate([triangles, q[:, [0, 1, 2]], q[:, [0, 2, 3]]])
            closed = _closed(triangles)
    m = seg.mesh_matrix()
    vertices = vertices @ m[:3, :3].T + m[:3, 3]
    if np.linalg.det(m[:3, :3]) < 0:
        triangles = triangles[:, ::-1]
    mass = seg.mass if seg.mass > 0 else None
    density = None if mass else DEFAULT_DENSITY
    props = None
    if mesh is not None and len(mesh.tetrahedra):
        props = geometry.tet_mass_properties(vertices, mesh.tetrahedra, mass=mass, density=density)
    elif closed and len(triangles):
        try:
            props = geometry.surface_mass_properties(vertices, triangles, mass=mass, density=density)
        except CoreError as exc:
            warnings.append(f"{path.name}: no mass properties: {exc}")
    else:
        warnings.append(f"{path.name}: the surface is not closed (not watertight); "
                        "no mass properties")
    return SegmentGeometry(vertices, np.asarray(triangles, np.int64), mesh, props, warnings)


def _closed(triangles):
    if not len(triangles):
        return False
    edges = np.sort(np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]]), 1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    return bool((counts == 2).all())
