"""The MEDIT mesh as both MEDIT readers build it: :class:`Mesh`, the keywords and their arrays,
and :func:`assemble`. Shared by ``medit`` (text, and the dispatch by suffix) and ``medit_binary``.
"""

from dataclasses import dataclass, field, fields

import numpy as np

# Element keywords: attribute, vertices per element (each record ends with a reference tag).
ELEMENTS = {
    "edges": ("edges", 2), "triangles": ("triangles", 3), "quadrilaterals": ("quadrilaterals", 4),
    "tetrahedra": ("tetrahedra", 4), "hexahedra": ("hexahedra", 8), "hexaedra": ("hexahedra", 8),
}
# Index lists: attribute, the entity their single column points at.
INDEX_LISTS = {
    "corners": ("corners", "vertices"), "requiredvertices": ("required_vertices", "vertices"),
    "ridges": ("ridges", "edges"), "requirededges": ("required_edges", "edges"),
    "requiredtriangles": ("required_triangles", "triangles"),
    "requiredquadrilaterals": ("required_quadrilaterals", "quadrilaterals"),
    "requiredtetrahedra": ("required_tetrahedra", "tetrahedra"),
}
# Index tables: attribute, per column the entity it points at ('face3'/'face4' = local face,
# a trailing '?' = 0 allowed for "none").
LINKS = {
    "normalatvertices": ("normal_at_vertices", ("vertices", "normals")),
    "normalattrianglevertices": ("normal_at_triangle_vertices", ("triangles", "vertices", "normals")),
    "normalatquadrilateralvertices": ("normal_at_quadrilateral_vertices",
                                      ("quadrilaterals", "vertices", "normals")),
    "tangentatedges": ("tangent_at_edges", ("edges", "vertices", "tangents")),
    "tangentatvertices": ("tangent_at_vertices", ("vertices", "tangents")),
    "coloratvertices": ("color_at_vertices", ("vertices", "colors")),
    "neighborattriangleedges": ("neighbor_at_triangle_edges", ("triangles", "face3", "triangles?")),
    "neighborattetrahedronfaces": ("neighbor_at_tetrahedron_faces",
                                   ("tetrahedra", "face4", "tetrahedra?")),
}
VECTORS = {"normals": "normals", "tangents": "tangents"}
# Keywords of the wider MEDIT/libMeshb family that are skipped with a warning.
SKIPPED = {"prisms": 7, "pyramids": 6, "trianglesp2": 7, "tetrahedrap2": 11, "edgesp2": 4}
KEYWORD_NAMES = {
    "vertices": "Vertices", "edges": "Edges", "triangles": "Triangles",
    "quadrilaterals": "Quadrilaterals", "tetrahedra": "Tetrahedra", "hexahedra": "Hexahedra",
    "corners": "Corners", "required_vertices": "RequiredVertices", "ridges": "Ridges",
    "required_edges": "RequiredEdges", "required_triangles": "RequiredTriangles",
    "required_quadrilaterals": "RequiredQuadrilaterals", "required_tetrahedra": "RequiredTetrahedra",
    "normals": "Normals", "tangents": "Tangents", "normal_at_vertices": "NormalAtVertices",
    "normal_at_triangle_vertices": "NormalAtTriangleVertices",
    "normal_at_quadrilateral_vertices": "NormalAtQuadrilateralVertices",
    "tangent_at_edges": "TangentAtEdges", "tangent_at_vertices": "TangentAtVertices",
    "colors": "Colors", "color_at_vertices": "ColorAtVertices",
    "neighbor_at_triangle_edges": "NeighborAtTriangleEdges",
    "neighbor_at_tetrahedron_faces": "NeighborAtTetrahedronFaces",
}


def _ints(cols):
    return field(default_factory=lambda: np.zeros((0, cols), np.int64) if cols else np.zeros(0, np.int64))


def _floats(cols):
    return field(default_factory=lambda: np.zeros((0, cols)))


@dataclass(eq=False)
class Mesh:
    """A MEDIT mesh: indices 0-based, a neighbour of none is -1.

    Attributes
    ----------
    vertices : (V, dim) ndarray
        float64.
    vertex_refs : (V,) ndarray
    edges, triangles, quadrilaterals, tetrahedra, hexahedra : (n, k) ndarray
        int64 vertex indices; each has a reference-tag array ``<name>_refs`` (n,).
    edges_refs, triangles_refs, quadrilaterals_refs, tetrahedra_refs, hexahedra_refs : (n,) ndarray
    corners, required_vertices, ridges, required_edges, required_triangles : (n,) ndarray
    required_quadrilaterals, required_tetrahedra : (n,) ndarray
        Index lists.
    normals, tangents : (n, dim) ndarray
    normal_at_vertices, normal_at_triangle_vertices, normal_at_quadrilateral_vertices : ndarray
    tangent_at_edges, tangent_at_vertices : ndarray
    colors : (n, c) ndarray
    color_at_vertices : (n, 2) ndarray
    neighbor_at_triangle_edges, neighbor_at_tetrahedron_faces : (n, 3) ndarray
        Links: (element, side, neighbour).
    version, dimension : int
    warnings : tuple of str
    """

    vertices: np.ndarray = _floats(3)
    vertex_refs: np.ndarray = _ints(0)
    edges: np.ndarray = _ints(2)
    edges_refs: np.ndarray = _ints(0)
    triangles: np.ndarray = _ints(3)
    triangles_refs: np.ndarray = _ints(0)
    quadrilaterals: np.ndarray = _ints(4)
    quadrilaterals_refs: np.ndarray = _ints(0)
    tetrahedra: np.ndarray = _ints(4)
    tetrahedra_refs: np.ndarray = _ints(0)
    hexahedra: np.ndarray = _ints(8)
    hexahedra_refs: np.ndarray = _ints(0)
    corners: np.ndarray = _ints(0)
    required_vertices: np.ndarray = _ints(0)
    ridges: np.ndarray = _ints(0)
    required_edges: np.ndarray = _ints(0)
    required_triangles: np.ndarray = _ints(0)
    required_quadrilaterals: np.ndarray = _ints(0)
    required_tetrahedra: np.ndarray = _ints(0)
    normals: np.ndarray = _floats(3)
    tangents: np.ndarray = _floats(3)
    normal_at_vertices: np.ndarray = _ints(2)
    normal_at_triangle_vertices: np.ndarray = _ints(3)
    normal_at_quadrilateral_vertices: np.ndarray = _ints(3)
    tangent_at_edges: np.ndarray = _ints(3)
    tangent_at_vertices: np.ndarray = _ints(2)
    colors: np.ndarray = _floats(3)
    color_at_vertices: np.ndarray = _ints(2)
    neighbor_at_triangle_edges: np.ndarray = _ints(3)
    neighbor_at_tetrahedron_faces: np.ndarray = _ints(3)
    version: int = 2
    dimension: int = 3
    warnings: tuple = ()

    @property
    def dim(self):
        return self.dimension

    def count(self, entity):
        """Number of entities of a kind ('vertices', 'triangles', ...)."""
        return len(getattr(self, entity))


ARRAY_FIELDS = [f.name for f in fields(Mesh) if f.name not in ("version", "dimension", "warnings")]


def assemble(values, version, dim, warnings):
    """A mesh from parsed arrays (text or binary), tangents renumbered where MMG numbered them after
    the normals.

    Parameters
    ----------
    values : dict
        {Mesh attribute: ndarray}.
    version, dim : int
    warnings : list of str
        Gains what was changed.

    Returns
    -------
    Mesh
    """
    mesh = Mesh(version=version, dimension=dim)
    if dim == 2:
        mesh.vertices = np.zeros((0, 2))
        mesh.normals = np.zeros((0, 2))
        mesh.tangents = np.zeros((0, 2))
    for name, value in values.items():
        setattr(mesh, name, value)
    _renumber_tangents(mesh, warnings)
    mesh.warnings = tuple(warnings)
    return mesh


def _renumber_tangents(mesh, warnings):
    """MMG numbers tangents after the normals (tangent k written as normals + k): undo that."""
    n_normals, n_tangents = len(mesh.normals), len(mesh.tangents)
    for attr in ("tangent_at_vertices", "tangent_at_edges"):
        col = getattr(mesh, attr)[:, -1]
        if col.size and n_normals and col.min() >= n_normals and col.max() < n_normals + n_tangents:
            col -= n_normals
            warnings.append(f"{KEYWORD_NAMES[attr]} numbers tangents after the {n_normals} normals "
                            "(as MMG writes them); renumbered")
