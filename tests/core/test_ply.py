"""PLY surfaces read through trimesh: a closed tetrahedron, and damaged files refused by name."""

import warnings

import numpy as np
import pytest

from core.errors import FormatError
from core.formats import ply

TETRAHEDRON = """ply
format ascii 1.0
element vertex 4
property float x
property float y
property float z
element face 4
property list uchar int vertex_indices
end_header
0 0 0
1 0 0
0 1 0
0 0 {z}
3 0 2 1
3 0 1 3
3 0 3 2
3 1 2 3
"""


def test_a_closed_tetrahedron_reads_with_its_vertices_and_faces(tmp_path):
    path = tmp_path / "t.ply"
    path.write_text(TETRAHEDRON.format(z=1))
    vertices, faces, closed = ply.read(path)
    assert np.array_equal(vertices, [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    assert faces.tolist() == [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]] and closed


def test_a_vertex_that_is_not_a_number_is_refused_naming_the_file(tmp_path):
    """A NaN coordinate would put a surface nowhere: refused, with no RuntimeWarning on the way."""
    path = tmp_path / "t.ply"
    path.write_text(TETRAHEDRON.format(z="nan"))
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        with pytest.raises(FormatError) as info:
            ply.read(path)
    assert str(info.value) == f"{path}: PLY: vertices of three finite coordinates"
