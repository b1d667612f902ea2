"""rotation_points.import_figure / export_figure: bones, DOFs, meshes, options, round trips."""

import math

import bpy
import numpy as np
import pytest
from helpers import refused_by_poll, reports_error, snapshot
from rig import ASSETS


def _import(**kw):
    bpy.ops.rotation_points.import_figure(filepath=str(kw.pop("path", ASSETS / "human16.atm")), **kw)
    return [o for o in bpy.data.objects if o.type == 'ARMATURE'][-1]


def _vec(v):
    return np.array(v[:])


def test_default_figure_bones(ext):
    arm = _import()
    fig = ext.core.formats.atm.read(ASSETS / "human16.atm")
    assert len(arm.data.bones) == 16
    for seg in fig.segments:
        bone = arm.data.bones[seg.name]
        assert np.allclose(_vec(bone.head_local), seg.joint.center, atol=1e-6)
        parent = fig.segments[seg.parent].name if seg.parent is not None else None
        assert (bone.parent.name if bone.parent else None) == parent
        if seg.children:
            child = fig.segments[seg.children[0]]
            assert np.allclose(_vec(bone.tail_local), child.joint.center, atol=1e-6)
    foot = arm.data.bones["LeftFoot"]
    assert (foot.tail_local - foot.head_local).normalized().y < -0.9  # along the foot, to the toe
    head = arm.data.bones["Head"]
    assert (head.tail_local - head.head_local).normalized().z > 0.9


def test_hinge_axis_is_a_bone_axis_and_turns_the_right_way(ext):
    arm = _import()
    fig = ext.core.formats.atm.read(ASSETS / "human16.atm")
    for name in ("LeftForearm", "RightShin"):
        seg = fig.segment(name)
        dof = seg.joint.dofs[0]
        bone = arm.data.bones[name]
        x = np.array(bone.matrix_local.col[0][:3])
        assert abs(abs(x @ dof.axis) - 1) < 1e-6
        pb = arm.pose.bones[name]
        assert pb.rotation_mode == 'ZYX' and tuple(pb.lock_rotation) == (False, True, True)
        con = pb.constraints["Limit Rotation"]
        sign = float(np.sign(x @ dof.axis))
        lo, hi = sorted((sign * math.radians(dof.lower), sign * math.radians(dof.upper)))
        assert con.use_limit_x and con.min_x == pytest.approx(lo) and con.max_x == pytest.approx(hi)
        assert con.owner_space == 'LOCAL'
        angle = math.radians(40)
        pb.rotation_euler.x = sign * angle
        bpy.context.view_layer.update()
        got = np.array((arm.matrix_world @ pb.tail)[:])
        c, r = seg.joint.center, np.array(bone.tail_local[:]) - seg.joint.center
        k = dof.axis
        cos, sin = math.cos(angle), math.sin(angle)
        want = c + r * cos + np.cross(k, r) * sin + k * (k @ r) * (1 - cos)  # Rodrigues
        assert np.allclose(got, want, atol=1e-5), name
        pb.rotation_euler.x = 0


def test_ball_joints_and_root(ext):
    arm = _import()
    thigh = arm.pose.bones["LeftThigh"]
    assert thigh.rotation_mode == 'YZX' and not any(thigh.lock_rotation)
    con = thigh.constraints["Limit Rotation"]
    assert con.use_limit_x and con.use_limit_y and con.use_limit_z
    root = arm.pose.bones["Hips"]
    assert not any(root.lock_location) and "Limit Location" in root.constraints
    assert tuple(arm.pose.bones["Chest"].lock_location) == (True, True, True)
    assert tuple(arm.pose.bones["Neck"].lock_rotation) == (True, True, True)


def test_segment_meshes_are_skinned_and_keep_tetrahedra(ext):
    arm = _import()
    fig = ext.core.formats.atm.read(ASSETS / "human16.atm")
    meshes = [o for o in bpy.data.objects if o.type == 'MESH']
    assert len(meshes) == 16
    for ob in meshes:
        assert ob.parent == arm and ob.modifiers["Armature"].object == arm
        assert list(ob.vertex_groups.keys()) == [ob.name]
        seg = fig.segment(ob.name)
        mesh = ext.core.formats.medit.read(fig.mesh_path(seg.index))
        assert len(ob.data.vertices) == len(mesh.vertices)
        store = ob.data["rotation_points_medit"]
        assert list(store["tetrahedra"]) == mesh.tetrahedra.ravel().tolist()
        props = ext.core.maths.geometry.tet_mass_properties(mesh.vertices, mesh.tetrahedra, mass=seg.mass)
        assert ob["rp_mass"] == pytest.approx(seg.mass) and ob["rp_volume"] == pytest.approx(props.volume)
        assert np.allclose(ob["rp_inertia"], props.inertia.ravel())
        about = props.inertia_about(seg.joint.center)
        assert np.allclose(ob["rp_inertia_about_joint"], about.ravel())
        tri, _ = ext.core.maths.geometry.surface(mesh.vertices, mesh.tetrahedra)
        assert len(ob.data.polygons) == len(tri)


def test_pose_moves_the_mesh_rigidly(ext):
    arm = _import()
    pb = arm.pose.bones["LeftShin"]
    pb.rotation_euler.x = math.radians(60)
    bpy.context.view_layer.update()
    ob = bpy.data.objects["LeftShin"]
    deps = bpy.context.evaluated_depsgraph_get()
    ev = ob.evaluated_get(deps).to_mesh()
    moved = np.array([v.co[:] for v in ev.vertices])
    ob.evaluated_get(deps).to_mesh_clear()
    rest = np.array([v.co[:] for v in ob.data.vertices])
    d0 = np.linalg.norm(rest - rest[0], axis=1)
    d1 = np.linalg.norm(moved - moved[0], axis=1)
    assert np.allclose(d0, d1, atol=1e-5) and not np.allclose(rest, moved, atol=1e-3)


def test_initial_values_become_the_pose(ext, tmp_path):
    fig = ext.core.formats.atm.read(ASSETS / "human16.atm")
    text = ext.core.formats.atm.dumps(fig)
    text = text.replace("JOINT LeftKnee\n  3 0.09 0 0.5\nDEGREES_OF_FREEDOM 1 0\n  VALUE 0",
                        "JOINT LeftKnee\n  3 0.09 0 0.5\nDEGREES_OF_FREEDOM 1 0\n  VALUE 30")
    assert "VALUE 30" in text
    for p in ASSETS.glob("*.mesh"):
        (tmp_path / p.name).write_bytes(p.read_bytes())
    (tmp_path / "f.atm").write_text(text)
    arm = _import(path=tmp_path / "f.atm")
    assert arm.pose.bones["LeftShin"].rotation_euler.x == pytest.approx(math.radians(30))


def test_options_replace_height_collection(ext):
    _import(collection="Figures")
    assert "Figures" in bpy.data.collections and len(bpy.data.collections["Figures"].objects) == 17
    arm = _import(replace=True, height=3.5)
    assert len([o for o in bpy.data.objects if o.type == 'ARMATURE']) == 1
    z = np.concatenate([[(o.matrix_world @ v.co).z for v in o.data.vertices]
                        for o in bpy.data.objects if o.type == 'MESH'])
    assert z.max() - z.min() == pytest.approx(3.5, rel=1e-6)
    fig = ext.core.formats.atm.read(ASSETS / "human16.atm")
    knee = np.array(arm.data.bones["LeftShin"].head_local[:])
    zs = np.concatenate([ext.core.formats.medit.read(fig.mesh_path(s.index)).vertices[:, 2] for s in fig.segments])
    # the height the armature records is the one its meshes stand at in the scene
    assert arm["rp_height"] == pytest.approx(z.max() - z.min(), rel=1e-6)
    assert np.allclose(knee, fig.segment("LeftShin").joint.center * 3.5 / np.ptp(zs), atol=1e-6)
    assert len([o for o in bpy.data.objects if o.type == 'ARMATURE']) == 1
    _import()
    assert len([o for o in bpy.data.objects if o.type == 'ARMATURE']) == 2


def test_export_round_trip_is_exact(ext, tmp_path):
    _import()
    bpy.ops.rotation_points.export_figure(filepath=str(tmp_path / "human16.atm"))
    for path in ASSETS.glob("*.mesh"):
        assert (tmp_path / path.name).read_text() == path.read_text(), path.name
    assert (tmp_path / "human16.atm").read_text() == (ASSETS / "human16.atm").read_text()


def test_real_meshes_as_one_segment_figures(ext, shared_mesh, tmp_path):
    for name in ("mmg_mmg3d_tinyBoxt.mesh", "mmg_adaptation_example0_cube.meshb",
                 "mmg_mmg3d_io_generic_cube.mesh"):
        bpy.ops.wm.read_homefile(use_empty=True)
        arm = _import(path=shared_mesh / name)
        mesh = ext.core.formats.medit.read(shared_mesh / name)
        ob = arm.children[0]
        assert len(ob.data.vertices) == len(mesh.vertices)
        assert ob["rp_volume"] == pytest.approx(np.abs(ext.core.maths.geometry.tet_volumes(
            mesh.vertices, mesh.tetrahedra)).sum())
        bpy.ops.rotation_points.export_figure(filepath=str(tmp_path / "out.atm"))
        back = ext.core.formats.medit.read(tmp_path / name)
        for attr in ext.core.formats.medit.ARRAY_FIELDS:
            assert np.array_equal(getattr(back, attr), getattr(mesh, attr)), (name, attr)


def test_surface_only_mesh_warns_when_open(ext, shared_mesh):
    arm = _import(path=shared_mesh / "mmg_mmgs_teapot.mesh")
    ob = arm.children[0]
    assert len(ob.data.polygons) == 11617 and "rp_mass" not in ob


def test_ply(ext):
    from conftest import shared_folder
    folder = shared_folder("ply")
    arm = _import(path=folder / "trimesh_fuze.ply")
    ob = arm.children[0]
    assert len(ob.data.vertices) == 502 and len(ob.data.polygons) == 1000
    assert ob["rp_density"] == pytest.approx(1000.0)
    bpy.ops.wm.read_homefile(use_empty=True)
    before = snapshot()
    with reports_error(f"{folder / 'trimesh_points_bin.ply'}: PLY: a PLY file with triangle faces"):
        _import(path=folder / "trimesh_points_bin.ply")
    assert snapshot() == before


def test_colours_from_color_at_vertices(ext, tmp_path):
    import importlib
    humanoid = importlib.import_module(ext.__name__ + ".core.synthetic.humanoid")
    mesh = humanoid.box_mesh((0, 0, 0), (0, 0, 1), (0.1, 0.1), (0.1, 0.1), cells=(1, 1, 1))
    mesh.colors = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    mesh.color_at_vertices = np.array([[0, 0], [1, 1]])
    ext.core.formats.medit.write(tmp_path / "c.mesh", mesh)
    arm = _import(path=tmp_path / "c.mesh")
    attr = arm.children[0].data.color_attributes["Col"]
    assert tuple(attr.data[0].color) == (1.0, 0.0, 0.0, 1.0)
    assert tuple(attr.data[1].color) == (0.0, 0.0, 1.0, 1.0)


def test_failures_leave_the_scene_as_it_was(ext, tmp_path, shared_mesh):
    _import()
    before = snapshot()
    bad = tmp_path / "bad.atm"
    bad.write_text((ASSETS / "human16.atm").read_text().replace("FROM 0 TO 140", "FROM 150 TO 140"))
    with reports_error(f"{bad}: line 204: FROM <= TO, got FROM 150.0 TO 140.0"):
        _import(path=bad)
    with reports_error(f"{shared_mesh / 'mmg_mmg2d_carretest.mesh'}: Dimension: a 3-D mesh for a figure segment"):
        _import(path=shared_mesh / "mmg_mmg2d_carretest.mesh", replace=True)
    assert snapshot() == before
    bpy.ops.wm.read_homefile(use_empty=True)
    with refused_by_poll("export_figure", "no imported figure in the scene (Add Figure first)"):
        bpy.ops.rotation_points.export_figure(filepath=str(tmp_path / "x.atm"))
    assert not (tmp_path / "x.atm").exists()


def test_menus_and_handler(ext):
    assert ext.operators.figure_io.menu_import in bpy.types.TOPBAR_MT_file_import._dyn_ui_initialize()
    assert ext.operators.figure_io.menu_export in bpy.types.TOPBAR_MT_file_export._dyn_ui_initialize()
    assert bpy.types.ROTATION_POINTS_FH_figure.bl_file_extensions == ".atm"
    for op in (bpy.types.ROTATION_POINTS_OT_import_figure, bpy.types.ROTATION_POINTS_OT_export_figure):
        assert 'UNDO' in op.bl_options


def test_euler_channels_follow_the_dof_convention(ext):
    """Posing a ball joint's Euler channels with DOF angles reproduces R(a1) R(a2) R(a3)."""
    arm = _import()
    fig = ext.core.formats.atm.read(ASSETS / "human16.atm")
    seg = fig.segment("LeftThigh")
    values = np.radians([[25.0, -15.0, 30.0]])
    import importlib
    kinematics = importlib.import_module(ext.__name__ + ".core.maths.kinematics")
    want = kinematics.dof_rotations(seg.joint, values)[0]
    spec = ext.core.bones.bone_layout(fig, [ext.core.figures.segment_geometry(fig, i)
                                              for i in range(len(fig.segments))])[seg.index]
    ch = ext.core.bones.channels(seg, spec)
    basis = ext.core.bones.bone_matrix(spec)
    pb = arm.pose.bones["LeftThigh"]
    euler = [0.0, 0.0, 0.0]
    for k, dof in enumerate(seg.joint.rotations):
        local = basis.T @ dof.axis
        axis = int(np.argmax(np.abs(local)))
        euler[axis] = float(np.sign(local[axis]) * values[0, k])
    pb.rotation_euler = euler
    bpy.context.view_layer.update()
    rest = np.array(arm.data.bones["LeftThigh"].matrix_local.to_3x3())
    posed = np.array(pb.matrix.to_3x3())
    assert np.allclose(posed @ rest.T, want, atol=1e-6)
    assert ch.rotation_mode == pb.rotation_mode
