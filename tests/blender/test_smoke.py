import bpy


def test_operator_registered(ext):
    assert hasattr(bpy.ops.rotation_points, "import_c3d")
    assert bpy.ops.rotation_points.import_c3d.idname() == "ROTATION_POINTS_OT_import_c3d"
