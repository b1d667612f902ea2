"""MEDIT meshes: the real files against oracle_mesh.json, round trips, errors."""

import json

import numpy as np
import pytest
from conftest import SHARED, shared_or_skip

from core.errors import CoreError, FormatError
from core.formats import medit
from core.maths import geometry

MESH_DIR = SHARED / "mesh"
FILES = sorted(p.name for p in MESH_DIR.glob("*.mesh*")) if MESH_DIR.is_dir() else []


@pytest.fixture(scope="module")
def oracle():
    return json.loads(shared_or_skip("oracle_mesh.json").read_text())["files"]


@pytest.mark.parametrize("name", FILES or ["none"])
def test_real_meshes_match_oracle(name, oracle):
    if not FILES:
        pytest.skip(f"no meshes at {MESH_DIR}: ../shared is absent")
    mesh = medit.read(MESH_DIR / name)
    o = oracle[name]["oracle"]
    assert len(mesh.vertices) == o["vertex_count"]
    assert len(mesh.tetrahedra) == o["tetra_count"]
    assert len(mesh.triangles) == o["triangle_count"]
    for keyword, count in o.get("section_counts", {}).items():
        attr = {v: k for k, v in medit.KEYWORD_NAMES.items()}.get(keyword, keyword.lower())
        assert mesh.count(attr) == count, keyword
    if "dimension" in o:
        assert mesh.dimension == o["dimension"] and mesh.vertices.shape[1] == o["dimension"]
        assert mesh.version == o["mesh_version"]
        assert np.allclose(mesh.vertices.min(axis=0), o["bbox_min"])
        assert np.allclose(mesh.vertices.max(axis=0), o["bbox_max"])
    if o.get("tetra_volume_total_abs") is not None:
        vol = geometry.tet_volumes(mesh.vertices, mesh.tetrahedra)
        assert np.abs(vol).sum() == pytest.approx(o["tetra_volume_total_abs"], rel=1e-9)
        if "tetra_negative_orientation_count" in o:
            assert int((vol < 0).sum()) == o["tetra_negative_orientation_count"]
            assert sorted(set(mesh.tetrahedra_refs.tolist())) == o["tetra_refs"]
    if o.get("surface_area_triangles") is not None:
        v = mesh.vertices[mesh.triangles]
        area = np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), axis=1).sum() / 2
        assert area == pytest.approx(o["surface_area_triangles"], rel=1e-9)


def test_tiny_box_reads_fast_enough_to_notice():
    """Not a timing assertion: checks the largest mesh parses completely and vectorised."""
    mesh = medit.read(shared_or_skip("mesh", "mmg_mmg3d_tinyBoxt.mesh"))
    assert mesh.tetrahedra.shape == (63434, 4)
    assert any("renumbered" in w for w in mesh.warnings)  # MMG numbers tangents after normals
    assert mesh.tangent_at_vertices[:, 1].max() < len(mesh.tangents)


@pytest.mark.parametrize("suffix", [".mesh", ".meshb"])
@pytest.mark.parametrize("name", FILES or ["none"])
def test_round_trip_everything_read(tmp_path, name, suffix):
    if not FILES:
        pytest.skip("../shared is absent")
    mesh = medit.read(MESH_DIR / name)
    if suffix == ".meshb" and mesh.count("colors"):
        pytest.skip("colours exist only in the text format")
    medit.write(tmp_path / f"copy{suffix}", mesh)
    back = medit.read(tmp_path / f"copy{suffix}")
    for attr in medit.ARRAY_FIELDS:
        assert np.array_equal(getattr(back, attr), getattr(mesh, attr)), attr
    assert back.dimension == mesh.dimension


def _text(body):
    return "MeshVersionFormatted 1\nDimension 3\n" + body


def test_dissertation_keywords_round_trip(tmp_path):
    body = """# comment between fields
Vertices
4
0 0 0 1
1 0 0 1
0 1 0 2
0 0 1 2
Tetrahedra 1
1 2 3 4 7
Colors 2 4
1 0 0 1
0 1 0 0.5
ColorAtVertices
2
1 1
2 2
NeighborAtTetrahedronFaces
4
1 1 0
1 2 0
1 3 0
1 4 0
End
"""
    path = tmp_path / "t.mesh"
    path.write_text(_text(body))
    mesh = medit.read(path)
    assert mesh.colors.shape == (2, 4) and mesh.color_at_vertices.tolist() == [[0, 0], [1, 1]]
    assert mesh.neighbor_at_tetrahedron_faces.tolist() == [[0, 0, -1], [0, 1, -1], [0, 2, -1], [0, 3, -1]]
    assert mesh.tetrahedra_refs.tolist() == [7]
    medit.write(tmp_path / "u.mesh", mesh)
    back = medit.read(tmp_path / "u.mesh")
    for attr in medit.ARRAY_FIELDS:
        assert np.array_equal(getattr(back, attr), getattr(mesh, attr)), attr
    tri, _ = geometry.surface(mesh.vertices, mesh.tetrahedra, mesh.neighbor_at_tetrahedron_faces)
    tri2, _ = geometry.surface(mesh.vertices, mesh.tetrahedra)
    assert sorted(map(tuple, np.sort(tri, 1))) == sorted(map(tuple, np.sort(tri2, 1)))


def test_unknown_keywords(tmp_path):
    path = tmp_path / "t.mesh"
    path.write_text(_text("Vertices 1\n0 0 0 0\nPrisms 1\n1 1 1 1 1 1 0\nWhatever 2\n1 2\n3 4\nEnd\n"))
    mesh = medit.read(path)
    assert len(mesh.warnings) == 2 and "Prisms" in mesh.warnings[0] and "Whatever" in mesh.warnings[1]
    path.write_text(_text("Vertices 1\n0 0 0 0\nMystery 2\n1 2 3\nEnd\n"))
    with pytest.raises(FormatError, match=r"line 5: .*'Mystery' is unknown"):
        medit.read(path)


@pytest.mark.parametrize("body,match", [
    ("Vertices 2\n0 0 0 0\n", r"line 4: Vertices: 2 records of 4 numbers need 8"),
    ("Vertices 1\n0 0 x 0\nEnd\n", r"line 4: Vertices record: a number, got 'x'"),
    ("Vertices 1\n0 0 0 0\nTriangles 1\n1 1 2 0\nEnd\n", r"Triangles record 1: an index from 1 to 1"),
    ("Vertices -3\nEnd\n", r"a record count of 0 or more"),
    ("Vertices 99999999999\n0 0 0 0\n", r"records of 4 numbers need"),
    ("Tetrahedra 1\n1 2 3 4 0\nEnd\n", r"Tetrahedra record 1: an index from 1 to 0"),
])
def test_bad_text(tmp_path, body, match):
    path = tmp_path / "bad.mesh"
    path.write_text(_text(body))
    with pytest.raises(FormatError, match=match):
        medit.read(path)


def test_a_vertex_that_is_not_finite_is_refused_naming_its_record(tmp_path):
    path = tmp_path / "bad.mesh"
    path.write_text(_text("Vertices 2\n0 0 0 0\n0 inf 1 0\nEnd\n"))
    with pytest.raises(FormatError) as info:
        medit.read(path)
    assert str(info.value) == f"{path}: Vertices record 2: finite coordinates, got 0.0 inf 1.0"


def test_missing_header_and_file(tmp_path):
    path = tmp_path / "bad.mesh"
    path.write_text("Vertices 1\n0 0 0 0\nEnd\n")
    with pytest.raises(FormatError, match="MeshVersionFormatted and Dimension before Vertices"):
        medit.read(path)
    with pytest.raises(CoreError, match="cannot read"):
        medit.read(tmp_path / "none.mesh")


def test_bad_binary(tmp_path):
    mesh = medit.read(shared_or_skip("mesh", "mmg_adaptation_example0_cube.meshb"))
    medit.write(tmp_path / "ok.meshb", mesh)
    data = (tmp_path / "ok.meshb").read_bytes()
    for cut in range(8, len(data), 331):
        (tmp_path / "bad.meshb").write_bytes(data[:cut])
        try:
            medit.read(tmp_path / "bad.meshb")
        except FormatError as exc:
            assert "bad.meshb" in str(exc)
    (tmp_path / "bad.meshb").write_bytes(b"\x07\x00\x00\x00" + data[4:])
    with pytest.raises(FormatError, match="byte-order code"):
        medit.read(tmp_path / "bad.meshb")
