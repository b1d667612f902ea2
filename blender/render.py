"""One headless picture: Workbench on the CPU, the figure in X-ray over red joint spheres."""

from pathlib import Path

import bpy
import numpy as np

from ..core.formats.atomic import atomic_path
from .workflow import SKELETON_TAG, figure_armature

SPHERE_RADIUS = 0.025   # metres: rendered joint markers
RESOLUTION = (640, 480)


def _look_at(cam, target):
    from mathutils import Vector
    direction = Vector(target) - cam.location
    cam.rotation_euler = direction.to_track_quat('-Z', 'Y').to_euler()


def still(context, filepath, frame):
    """Render frame ``frame`` to ``filepath`` (PNG); returns the path."""
    scene = context.scene
    scene.frame_set(int(frame))
    skeleton = [c for c in bpy.data.collections if c.get(SKELETON_TAG)]
    coll = bpy.data.collections.new("Render Helpers")
    scene.collection.children.link(coll)
    mesh = bpy.data.meshes.new("Joint Sphere")
    import bmesh
    bm = bmesh.new()
    bmesh.ops.create_uvsphere(bm, u_segments=16, v_segments=8, radius=SPHERE_RADIUS)
    bm.to_mesh(mesh)
    bm.free()
    points = []
    for empty in (o for c in skeleton for o in c.objects if o.empty_display_type == 'SPHERE'):
        ob = bpy.data.objects.new(f"Render {empty.name}", mesh)
        ob.color = (0.9, 0.1, 0.1, 1.0)
        con = ob.constraints.new('COPY_LOCATION')
        con.target = empty
        coll.objects.link(ob)
        points.append(empty.matrix_world.translation[:])
    arm = figure_armature(scene)
    if arm is not None:
        for child in arm.children:
            child.color = (0.55, 0.65, 0.8, 1.0)
    pts = np.array(points) if points else np.array([[0, 0, 1.0]])
    centre = (np.nanmin(pts, axis=0) + np.nanmax(pts, axis=0)) / 2
    extent = float(np.nanmax(np.ptp(pts, axis=0))) + 0.6
    cam_data = bpy.data.cameras.new("Demo Camera")
    cam = bpy.data.objects.new("Demo Camera", cam_data)
    coll.objects.link(cam)
    direction = np.array([0.55, -0.8, 0.25])
    cam.location = tuple(centre + direction / np.linalg.norm(direction) * extent * 2.2)
    _look_at(cam, centre)
    scene.camera = cam
    scene.render.engine = 'BLENDER_WORKBENCH'
    shading = scene.display.shading
    shading.light = 'STUDIO'
    shading.color_type = 'OBJECT'
    shading.show_xray = True
    shading.xray_alpha = 0.6
    scene.render.resolution_x, scene.render.resolution_y = RESOLUTION
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = 'PNG'
    path = Path(filepath).resolve()
    with atomic_path(path) as tmp:
        scene.render.filepath = str(tmp)
        bpy.ops.render.render(write_still=True)
    return path
