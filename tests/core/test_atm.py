"""ATM figures: the bundled human16, every keyword, validation errors, round trip."""

import numpy as np
import pytest

from core.errors import CoreError, FormatError
from core.files import ASSETS
from core.formats import atm, markerset, medit
from core.maths import geometry
from core.synthetic import humanoid

APPENDIX = """FIGURE myFigure   // the appendix example, completed
SEGMENTS 2
MESH 0 a.mesh
NAME Hips
MASS 30.0 // kg
SCALE_XYZ 0.2 0.2 1.0
TRANSLATE_X 1.5
TRANSLATE_Y 1.5
TRANSLATE_Z 1.5
TRANSLATE_XYZ 1.5 2.5 3.5
ROTATE_X 35.2
ROTATE_Y 10
ROTATE_Z -5
PARENT -1
CHILDREN 1
  1 // Chest
ENDMESH
MESH 1 b.mesh
NAME Chest
MASS 20
PARENT 0 // hips
JOINT Waist
  3 0.994765 1.002953 1.084350
DEGREES_OF_FREEDOM 1 1
  VALUE 0.0
  3 -0.257042 0.966392 -0.003915
  FROM -93.199994 TO 29.000000
  VALUE 0.1       # metres
  3 0 0 2
  FROM -1 TO 1
CHILDREN 0
ENDMESH
ENDFIGURE
"""


@pytest.fixture
def folder(tmp_path):
    mesh = humanoid.box_mesh((0, 0, 0), (0, 0, 1), (0.1, 0.1), (0.1, 0.1), cells=(1, 1, 1))
    medit.write(tmp_path / "a.mesh", mesh)
    medit.write(tmp_path / "b.mesh", mesh)
    return tmp_path


def _write(folder, text, name="f.atm"):
    (folder / name).write_text(text)
    return folder / name


def test_appendix_example(folder):
    fig = atm.read(_write(folder, APPENDIX))
    hips, chest = fig.segments
    assert fig.name == "myFigure" and fig.root is hips and hips.children == (1,)
    assert chest.parent == 0 and chest.joint.name == "Waist"
    assert np.allclose(chest.joint.center, [0.994765, 1.002953, 1.084350])
    rot, tr = chest.joint.dofs
    assert rot.kind == "rotation" and tr.kind == "translation" and tr.value == 0.1
    assert np.isclose(np.linalg.norm(rot.axis), 1) and np.allclose(tr.axis, [0, 0, 1])
    assert (rot.lower, rot.upper) == (-93.199994, 29.0)
    assert [k for k, _ in hips.transforms] == ["SCALE_XYZ", "TRANSLATE_X", "TRANSLATE_Y", "TRANSLATE_Z",
                                                "TRANSLATE_XYZ", "ROTATE_X", "ROTATE_Y", "ROTATE_Z"]
    m = hips.mesh_matrix()
    p = np.array([1.0, 1.0, 1.0, 1.0])
    q = np.diag([0.2, 0.2, 1.0, 1]) @ p
    q[:3] += [1.5, 1.5, 1.5]
    q[:3] += [1.5, 2.5, 3.5]
    for axis, deg in ((0, 35.2), (1, 10.0), (2, -5.0)):
        c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
        i, j = [(1, 2), (2, 0), (0, 1)][axis]
        r = np.eye(4)
        r[i, i] = r[j, j] = c
        r[i, j], r[j, i] = -s, s
        q = r @ q
    assert np.allclose(m @ p, q)


def test_round_trip(folder):
    fig = atm.read(_write(folder, APPENDIX))
    atm.write(folder / "g.atm", fig)
    back = atm.read(folder / "g.atm")
    assert atm.dumps(back) == atm.dumps(fig)
    for a, b in zip(fig.segments, back.segments):
        assert a.transforms == b.transforms and a.children == b.children and a.mass == b.mass


@pytest.mark.parametrize("change,match", [
    (("SEGMENTS 2", "SEGMENTS 3"), r"3 segments as SEGMENTS says, found 2"),
    (("PARENT 0 // hips", "PARENT 5"), r"a PARENT index from 0 to 1"),
    (("PARENT 0 // hips", "PARENT 1"), r"PARENT index from 0 to 1 other than the segment itself"),
    (("PARENT -1", "PARENT 1"), r"exactly one root"),
    (("CHILDREN 1\n  1 // Chest", "CHILDREN 0"), r"CHILDREN of segment 0 to match"),
    (("FROM -93.199994 TO 29.000000", "FROM 30 TO 29"), r"line 27: FROM <= TO"),
    (("DEGREES_OF_FREEDOM 1 1", "DEGREES_OF_FREEDOM 2 1"), r"DEGREES_OF_FREEDOM counts more"),
    (("DEGREES_OF_FREEDOM 1 1", "DEGREES_OF_FREEDOM 1 0"), r"1 freedoms as DEGREES_OF_FREEDOM says"),
    (("3 0 0 2", "3 0 0 0"), r"a non-zero freedom axis"),
    (("3 0 0 2", "2 0 0"), r"dimension count 3, got 2"),
    (("MASS 20", "MASS heavy"), r"line 20: the mass \(kg\) \(a number\), got 'heavy'"),
    (("MASS 20", "COLOUR red"), r"a segment keyword"),
    (("MESH 1 b.mesh", "MESH 0 b.mesh"), r"0 is used twice"),
    (("MESH 1 b.mesh", "MESH 1 missing.mesh"), r"an existing mesh file"),
    (("MESH 1 b.mesh", "MESH 1 ../outside.mesh"), r"points outside it"),
    (("ENDFIGURE", ""), r"MESH or ENDFIGURE, but the file ends"),
])
def test_validation(folder, change, match):
    with pytest.raises(FormatError, match=match):
        atm.read(_write(folder, APPENDIX.replace(*change)))


def test_a_huge_freedom_axis_is_normalised_without_overflow(folder):
    """An axis written with 1e308 components (a damaged file) is read as its direction, without
    the RuntimeWarning squaring it would raise."""
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        fig = atm.read(_write(folder, APPENDIX.replace("3 0 0 2", "3 1e308 0 1e308")))
    assert np.allclose(fig.segments[1].joint.dofs[1].axis, [np.sqrt(0.5), 0, np.sqrt(0.5)])


def test_cycle(folder):
    text = APPENDIX.replace("PARENT -1", "PARENT 1").replace("CHILDREN 1\n  1 // Chest", "CHILDREN 1\n 1")
    text = text.replace("PARENT 0 // hips", "PARENT 0").replace("CHILDREN 0", "CHILDREN 1\n 0")
    with pytest.raises(FormatError, match="exactly one root"):
        atm.read(_write(folder, text))


def test_outside_allowed_when_asked(folder):
    (folder / "sub").mkdir()
    path = _write(folder / "sub", APPENDIX.replace("a.mesh", "../a.mesh").replace("b.mesh", "../b.mesh"))
    assert len(atm.read(path, allow_outside=True).segments) == 2
    with pytest.raises(FormatError, match="outside"):
        atm.read(path)


def test_bundled_human16():
    fig = atm.read(ASSETS / "human16.atm")
    assert fig.name == "human16" and len(fig.segments) == 16 and fig.root.name == "Hips"
    names = {s.name for s in fig.segments}
    for side in ("Left", "Right"):
        for part in ("UpperArm", "Forearm", "Hand", "Thigh", "Shin", "Foot"):
            assert side + part in names
    assert {"Hips", "Chest", "Neck", "Head"} <= names
    total = sum(s.mass for s in fig.segments)
    assert 60 <= total <= 90
    for hinge in ("LeftForearm", "RightForearm", "LeftShin", "RightShin"):
        assert len(fig.segment(hinge).joint.dofs) == 1
    for s in fig.segments:
        mesh = medit.read(fig.mesh_path(s.index))
        props = geometry.tet_mass_properties(mesh.vertices, mesh.tetrahedra, mass=s.mass)
        assert 700 < props.density < 1600, s.name  # body tissue is about 1000 kg/m^3
        assert (geometry.tet_volumes(mesh.vertices, mesh.tetrahedra) > 0).all()
        if s.parent is not None:
            parent = fig.segments[s.parent]
            assert s.joint.center[2] <= parent.joint.center[2] + 0.6
    heights = np.concatenate([medit.read(fig.mesh_path(s.index)).vertices for s in fig.segments])
    assert heights[:, 2].min() >= -1e-9 and 1.6 < heights[:, 2].max() < 1.9


def test_bundled_assets_are_what_the_generator_writes(tmp_path):
    humanoid.write_assets(tmp_path)
    for path in sorted(tmp_path.iterdir()):
        assert path.read_text() == (ASSETS / path.name).read_text(), path.name
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.name for p in ASSETS.iterdir())


def test_bundled_marker_set():
    fig = atm.read(ASSETS / "human16.atm")
    ms = markerset.read(ASSETS / "cmu41.txt")
    markerset.check_against(ms, fig)
    assert len(ms.markers) == 41
    expect = {"Hips": "LFWT RFWT LBWT RBWT", "Chest": "C7 T10 CLAV STRN RBAC LSHO RSHO",
              "Head": "LFHD RFHD LBHD RBHD", "LeftUpperArm": "LUPA LELB",
              "LeftForearm": "LFRM LWRA LWRB", "LeftHand": "LFIN", "LeftThigh": "LTHI LKNE",
              "LeftShin": "LSHN LANK", "LeftFoot": "LHEE LTOE LMT5"}
    for seg, labels in expect.items():
        assert sorted(m.label for m in ms.on_segment(seg)) == sorted(labels.split())
        right = seg.replace("Left", "Right")
        want = sorted(lb.replace("L", "R", 1) if lb[0] == "L" else lb for lb in labels.split())
        if right != seg:
            assert sorted(m.label for m in ms.on_segment(right)) == want
    by = ms.by_label()
    assert np.allclose(by["LKNE"].position * [-1, 1, 1], by["RKNE"].position)


def test_markerset_errors(tmp_path):
    path = tmp_path / "m.txt"
    path.write_text("MARKERSET x\nA Seg 1 2 3 desc\nA Seg\n")
    with pytest.raises(FormatError, match="line 3: a new label; 'A' is already on line 2"):
        markerset.read(path)
    path.write_text("MARKERSET x\nA Seg 1 2\n")
    with pytest.raises(FormatError, match="three coordinates"):
        markerset.read(path)
    path.write_text("A Seg\n")
    with pytest.raises(FormatError, match="MARKERSET"):
        markerset.read(path)
    path.write_text("MARKERSET x\nA Nowhere\n")
    fig = atm.read(ASSETS / "human16.atm")
    with pytest.raises(CoreError, match="Nowhere"):
        markerset.check_against(markerset.read(path), fig)
    path.write_text("MARKERSET x\nFIGURE f\nA Seg  label only\n")
    ms = markerset.read(path)
    assert ms.figure == "f" and ms.markers[0].position is None and ms.markers[0].description == "label only"
    markerset.write(tmp_path / "n.txt", ms)
    assert markerset.dumps(markerset.read(tmp_path / "n.txt")) == markerset.dumps(ms)
