"""View3D > Sidebar > Rotation Points."""

import bpy

from ..blender.figure import FIGURE_TAG
from ..blender.markers import TAKE_TAG


def takes(scene):
    """Collections of imported captures linked (at any depth) in ``scene``."""
    return [c for c in scene.collection.children_recursive if c.get(TAKE_TAG)]


def figures(scene):
    """Armatures of imported figures in ``scene``."""
    return [o for o in scene.objects if o.type == 'ARMATURE' and o.get(FIGURE_TAG)]


class VIEW3D_PT_rotation_points(bpy.types.Panel):
    bl_idname = "VIEW3D_PT_rotation_points"
    bl_label = "Rotation Points"
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = "Rotation Points"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.rotation_points
        col = layout.column(align=True)
        col.label(text="Figure")
        row = col.row(align=True)
        row.operator("rotation_points.import_figure", text="Add Figure...", icon='ARMATURE_DATA')
        row.operator("rotation_points.export_figure", text="Export...", icon='EXPORT')
        for ob in figures(context.scene):
            col.label(text=f"{ob.name}: {len(ob.data.bones)} segments", icon='OUTLINER_OB_ARMATURE')
        col = layout.column(align=True)
        col.label(text="Motion Data")
        col.operator("rotation_points.import_c3d", text="Import C3D...", icon='IMPORT')
        layout.prop(settings, "show_takes")
        if not settings.show_takes:
            return
        found = takes(context.scene)
        if not found:
            layout.label(text="No capture imported", icon='INFO')
        for coll in found:
            box = layout.box()
            box.label(text=coll.name, icon='OUTLINER_COLLECTION')
            box.label(text=f"{coll['c3d_markers']} markers, {coll['c3d_frames']} frames "
                           f"at {coll['c3d_rate']:g} Hz ({coll['c3d_units']})")


classes = (VIEW3D_PT_rotation_points,)
