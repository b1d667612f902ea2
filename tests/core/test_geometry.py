"""Surfaces and mass properties: closed-form box, trimesh on the extracted surface."""

import numpy as np
import pytest

from core.errors import CoreError
from core.maths import geometry
from core.synthetic import humanoid


@pytest.fixture
def box():
    return humanoid.box_mesh((0, 0, 0), (0, 0, 2.0), (0.5, 0.25), (0.5, 0.25), cells=(2, 3, 4))


def test_box_closed_form(box):
    props = geometry.tet_mass_properties(box.vertices, box.tetrahedra, mass=6.0)
    a, b, c = 1.0, 0.5, 2.0
    assert props.volume == pytest.approx(a * b * c)
    assert props.density == pytest.approx(6.0)
    assert np.allclose(props.centre, [0, 0, 1.0])
    want = 6.0 / 12 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    assert np.allclose(props.inertia, want)
    about_base = props.inertia_about([0, 0, 0])
    assert np.allclose(about_base, want + 6.0 * np.diag([1.0, 1.0, 0.0]))


def test_surface_is_closed_and_outward(box):
    tri, warnings = geometry.surface(box.vertices, box.tetrahedra)
    assert warnings == []
    surf = geometry.surface_mass_properties(box.vertices, tri, mass=6.0)
    tet = geometry.tet_mass_properties(box.vertices, box.tetrahedra, mass=6.0)
    assert surf.volume == pytest.approx(tet.volume)
    assert np.allclose(surf.inertia, tet.inertia) and np.allclose(surf.centre, tet.centre)
    edges = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    assert (counts == 2).all()  # every edge shared by two triangles: watertight


def test_trimesh_agrees_on_a_real_mesh():
    trimesh = pytest.importorskip("trimesh")
    from conftest import shared_or_skip

    from core.formats import medit
    mesh = medit.read(shared_or_skip("mesh", "mmg_mmg3d_tinyBoxt.mesh"))
    tri, _ = geometry.surface(mesh.vertices, mesh.tetrahedra)
    props = geometry.tet_mass_properties(mesh.vertices, mesh.tetrahedra, mass=5.0)
    tm = trimesh.Trimesh(mesh.vertices, tri, process=False)
    assert tm.is_watertight and tm.is_winding_consistent and tm.volume > 0
    tm.density = props.density
    assert tm.volume == pytest.approx(props.volume, rel=1e-9)
    assert np.allclose(tm.center_mass, props.centre)
    assert np.allclose(tm.moment_inertia, props.inertia, atol=1e-9)


def test_inverted_tetrahedra_are_reported(box):
    flipped = box.tetrahedra.copy()
    flipped[:5] = flipped[:5][:, [1, 0, 2, 3]]
    tri, warnings = geometry.surface(box.vertices, flipped)
    assert "5 of" in warnings[0] and "negative volume" in warnings[0]
    good, _ = geometry.surface(box.vertices, box.tetrahedra)
    assert sorted(map(tuple, tri)) == sorted(map(tuple, good))


def test_errors():
    with pytest.raises(CoreError):
        geometry.tet_mass_properties(np.zeros((4, 3)), np.zeros((0, 4), int))
    with pytest.raises(CoreError, match="no volume"):
        geometry.tet_mass_properties(np.zeros((4, 3)), [[0, 1, 2, 3]])
    with pytest.raises(CoreError, match="not both"):
        geometry.tet_mass_properties(np.eye(4)[:, :3], [[0, 1, 2, 3]], mass=1, density=1)
