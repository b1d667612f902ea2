"""Tetrahedral geometry: signed volumes, the outward surface, mass properties (appendix 7.2)."""

from dataclasses import dataclass

import numpy as np

from ..errors import CoreError

# Faces of tetrahedron (a, b, c, d), face f opposite vertex f, wound outward when
# det(b - a, c - a, d - a) > 0.
TET_FACES = np.array([[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]])


def tet_volumes(vertices, tetrahedra):
    """Signed volumes of tetrahedra.

    Parameters
    ----------
    vertices : (V, 3) array_like
        Metres.
    tetrahedra : (K, 4) array_like
        0-based vertex indices.

    Returns
    -------
    (K,) ndarray
        m^3, positive for right-handed tetrahedra.

    Examples
    --------
    >>> tet_volumes(np.eye(4)[:, 1:], [[0, 1, 2, 3]]).round(6).tolist()
    [0.166667]
    """
    v = np.asarray(vertices, dtype=np.float64)
    t = np.asarray(tetrahedra)
    a, b, c, d = (v[t[:, i]] for i in range(4))
    return np.einsum("ij,ij->i", np.cross(b - a, c - a), d - a) / 6.0


def surface(vertices, tetrahedra, neighbors=None):
    """The outward-wound boundary of a tetrahedral mesh: faces used by exactly one tetrahedron.

    Parameters
    ----------
    vertices : (V, 3) array_like
    tetrahedra : (K, 4) array_like
        0-based.
    neighbors : (n, 3) array_like or None
        The mesh's NeighborAtTetrahedronFaces (0-based ``tet, face, neighbour or -1``), used when
        it lists all four faces of every tetrahedron.

    Returns
    -------
    (ndarray, list of str)
        Triangles (T, 3) and warnings (faces shared by more than two tetrahedra, say).
    """
    tets = np.asarray(tetrahedra, dtype=np.int64)
    warnings = []
    if len(tets) == 0:
        return np.zeros((0, 3), np.int64), warnings
    vol = tet_volumes(vertices, tets)
    negative = vol < 0
    if negative.any():
        warnings.append(f"{int(negative.sum())} of {len(tets)} tetrahedra have negative volume "
                        "(inverted winding); their faces were turned outward")
    faces = tets[:, TET_FACES]                          # (K, 4, 3)
    faces[negative] = faces[negative][:, :, ::-1]
    if neighbors is not None and len(neighbors) == 4 * len(tets):
        nb = np.asarray(neighbors, dtype=np.int64)
        open_faces = nb[nb[:, 2] < 0]
        return faces[open_faces[:, 0], open_faces[:, 1]], warnings
    flat = faces.reshape(-1, 3)
    key_sorted = np.sort(flat, axis=1)
    n = int(flat.max()) + 1
    if n < 2_000_000:  # one int64 key per face: n**3 stays below 2**63
        keys = (key_sorted[:, 0] * n + key_sorted[:, 1]) * n + key_sorted[:, 2]
        _, inverse, counts = np.unique(keys, return_inverse=True, return_counts=True)
    else:
        _, inverse, counts = np.unique(key_sorted, axis=0, return_inverse=True, return_counts=True)
    once = counts[np.ravel(inverse)] == 1
    if (counts > 2).any():
        warnings.append(f"{int((counts > 2).sum())} faces are shared by more than two tetrahedra "
                        "(the mesh is not a manifold)")
    return flat[once], warnings


def quadric(rho):
    """Q(rho) = |rho|^2 I - rho rho^T, the inertia kernel (appendix eq. 376).

    Parameters
    ----------
    rho : (..., 3) array_like

    Returns
    -------
    (..., 3, 3) ndarray
    """
    rho = np.asarray(rho, dtype=np.float64)
    eye = np.eye(3) * np.einsum("...i,...i->...", rho, rho)[..., None, None]
    return eye - rho[..., :, None] * rho[..., None, :]


@dataclass(frozen=True, eq=False)
class MassProperties:
    """Mass properties of a solid; ``inertia_about(point)`` for any other point (parallel axes).

    Attributes
    ----------
    volume : float
        m^3.
    mass : float
        kg.
    density : float
        kg/m^3.
    centre : (3,) ndarray
        Centre of mass, metres.
    inertia : (3, 3) ndarray
        kg m^2 about the centre of mass.
    """

    volume: float
    mass: float
    density: float
    centre: np.ndarray
    inertia: np.ndarray

    def inertia_about(self, point):
        return self.inertia + self.mass * quadric(self.centre - np.asarray(point, dtype=np.float64))

    def mapped(self, matrix, origin, new_origin):
        """The properties of the solid moved by ``v -> new_origin + matrix @ (v - origin)``
        (matrix (3, 3) invertible, points (3,) metres), its mass kept.

        >>> p = MassProperties(1.0, 2.0, 2.0, np.zeros(3), np.eye(3))
        >>> q = p.mapped(2 * np.eye(3), np.zeros(3), np.ones(3))
        >>> round(q.volume, 12), round(q.density, 12), q.centre.tolist(), float(q.inertia[0, 0])
        (8.0, 0.25, [1.0, 1.0, 1.0], 4.0)
        """
        M = np.asarray(matrix, dtype=np.float64)
        volume = self.volume * abs(float(np.linalg.det(M)))
        second = 0.5 * np.trace(self.inertia) * np.eye(3) - self.inertia
        second = M @ second @ M.T
        centre = np.asarray(new_origin, dtype=np.float64) + M @ (self.centre - np.asarray(origin, dtype=np.float64))
        return MassProperties(volume=volume, mass=self.mass, density=self.mass / volume, centre=centre,
                              inertia=np.trace(second) * np.eye(3) - second)


def _solid(corners, volumes, mass, density):
    """Mass properties from tetrahedra corners (K, 4, 3) with (signed) volumes (K,)."""
    total = float(volumes.sum())
    if total <= 0:
        raise CoreError("the solid encloses no volume (open, empty or wound inward)")
    if mass is not None and density is not None:
        raise CoreError("give mass or density, not both")
    rho = float(mass) / total if mass is not None else float(density if density is not None else 1.0)
    m_t = rho * volumes
    cm_t = corners.mean(axis=1)
    centre = (m_t[:, None] * cm_t).sum(axis=0) / m_t.sum()
    own = quadric(corners - cm_t[:, None, :]).sum(axis=1) / 20.0
    inertia = np.einsum("k,kij->ij", m_t, quadric(cm_t - centre) + own)
    return MassProperties(volume=total, mass=float(m_t.sum()), density=rho, centre=centre,
                          inertia=inertia)


def tet_mass_properties(vertices, tetrahedra, mass=None, density=None):
    """Mass properties of a uniform tetrahedral solid (appendix 7.2, eqs. 373-376).

    Parameters
    ----------
    vertices : (V, 3) array_like
        Metres.
    tetrahedra : (K, 4) array_like
        0-based; inverted tetrahedra count with their absolute volume.
    mass : float or None
        Kilograms (the density follows from the volume).
    density : float or None
        kg/m^3; with neither mass nor density, 1.

    Returns
    -------
    MassProperties

    Raises
    ------
    CoreError
        For no tetrahedra, no volume, or both mass and density.
    """
    v = np.asarray(vertices, dtype=np.float64)
    t = np.asarray(tetrahedra, dtype=np.int64)
    if len(t) == 0:
        raise CoreError("mass properties need at least one tetrahedron")
    return _solid(v[t], np.abs(tet_volumes(v, t)), mass, density)


def surface_mass_properties(vertices, triangles, mass=None, density=None):
    """Mass properties of the solid a closed, outward-wound triangle surface bounds (each triangle
    with the origin forms a signed tetrahedron).

    Parameters
    ----------
    vertices : (V, 3) array_like
        Metres.
    triangles : (T, 3) array_like
        0-based.
    mass, density : float or None
        As for :func:`tet_mass_properties`.

    Returns
    -------
    MassProperties

    Raises
    ------
    CoreError
        For a surface that encloses no volume (open, empty or wound inward).
    """
    v = np.asarray(vertices, dtype=np.float64)
    tri = np.asarray(triangles, dtype=np.int64)
    if len(tri) == 0:
        raise CoreError("mass properties need at least one triangle")
    corners = np.concatenate([np.zeros((len(tri), 1, 3)), v[tri]], axis=1)
    a, b, c, d = (corners[:, i] for i in range(4))
    volumes = np.einsum("ij,ij->i", np.cross(b - a, c - a), d - a) / 6.0
    return _solid(corners, volumes, mass, density)
