"""View3D > Sidebar > Rotation Points: files, options, drawing, analysis, export."""

import bpy

from ..blender.figure import figure_armatures
from ..blender.markers import takes
from ..blender.workflow import panel_markerset


class ROTATION_POINTS_UL_joints(bpy.types.UIList):
    """Solved joints; those with warnings stand out."""

    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index=0):
        row = layout.row(align=True)
        row.alert = bool(item.warnings) or not item.solved
        kind_icon = {'hinge': 'CON_ROTLIMIT', 'ball': 'SPHERE', 'fixed': 'LOCKED'}.get(item.kind, 'ERROR')
        row.label(text=item.name, icon='ERROR' if item.implausible else kind_icon)
        if item.solved:
            row.label(text=f"{item.std_error * 1000:.1f} mm, {item.data_share * 100:.0f}% data")
        else:
            row.label(text=item.kind)


def _files(layout, settings):
    box = layout.box()
    box.label(text="Files", icon='FILE_FOLDER')
    box.prop(settings, "markerset_dir")
    box.prop(settings, "markerset_file")
    row = box.row(align=True)
    row.prop(settings, "figure_path")
    op = row.operator("rotation_points.import_figure", text="", icon='ARMATURE_DATA')
    op.filepath = bpy.path.abspath(settings.figure_path) if settings.figure_path else ""
    op.replace, op.height = settings.replace_figure, settings.figure_height
    row = box.row(align=True)
    row.prop(settings, "motion_path")
    op = row.operator("rotation_points.import_c3d", text="", icon='IMPORT')
    op.filepath = bpy.path.abspath(settings.motion_path) if settings.motion_path else ""
    op.units = 'FT' if settings.feet_to_metres else 'AUTO'
    op.rate_scale = 2.0 if settings.double_rate else 1.0
    op.height = settings.data_height
    row = box.row(align=True)
    row.prop(settings, "correlation_path")
    row = box.row(align=True)
    row.operator("rotation_points.save_correlation", text="Save Temp Correlation").markerset = \
        panel_markerset(settings)
    row.operator("rotation_points.load_correlation", text="Get Correlation").markerset_dir = settings.markerset_dir


def _options(layout, settings):
    box = layout.box()
    box.label(text="Options", icon='PREFERENCES')
    row = box.row(align=True)
    row.prop(settings, "replace_figure", toggle=True)
    row.prop(settings, "feet_to_metres", toggle=True)
    row.prop(settings, "double_rate", toggle=True)
    box.prop(settings, "data_height")
    box.prop(settings, "figure_height")


def _drawing(layout, settings):
    box = layout.box()
    box.label(text="Drawing", icon='HIDE_OFF')
    col = box.column(align=True)
    for name in ("show_data_paths", "show_figures", "draw_floor", "show_joint_spheres", "show_joint_axes"):
        col.prop(settings, name)


def _analysis(layout, settings, scene):
    box = layout.box()
    box.label(text="Analysis", icon='CON_PIVOT')
    op = box.operator("rotation_points.solve", text="Solve", icon='PLAY')
    op.figure, op.markerset = settings.figure_path, panel_markerset(settings)
    op.markerset_dir, op.correlation = settings.markerset_dir, settings.correlation_path
    _found(box, scene)
    box.template_list("ROTATION_POINTS_UL_joints", "", settings, "joints", settings, "joint_index", rows=5)
    if 0 <= settings.joint_index < len(settings.joints):
        j = settings.joints[settings.joint_index]
        col = box.column(align=True)
        col.label(text=f"{j.name} ({j.segment}): {j.kind}, {j.samples} samples")
        col.label(text=f"RMS {j.rms * 1000:.2f} mm, std error {j.std_error * 1000:.2f} mm")
        if j.solved:
            col.label(text=f"{j.method or '-'}; {j.data_share * 100:.0f}% from the motion, the rest anatomy"
                      + (f" ({j.prior_source})" if j.prior_source else ""))
        if j.warnings:
            warn = col.row()
            warn.alert = True
            warn.label(text=j.warnings, icon='ERROR')
        row = box.row(align=True)
        row.prop(settings, "taylor_freedoms", expand=True)
        if settings.taylor_freedoms == 'ONE':
            row.prop(settings, "taylor_dof")
        row = box.row(align=True)
        row.prop(settings, "taylor_start")
        row.prop(settings, "taylor_end")
        row.prop(settings, "taylor_order")
        op = box.operator("rotation_points.fit_taylor", text="Fit Taylor", icon='FCURVE')
        op.joint, op.frame_start, op.frame_end = j.name, settings.taylor_start, settings.taylor_end
        op.order, op.dof, op.freedoms = settings.taylor_order, settings.taylor_dof, settings.taylor_freedoms
        row = box.row(align=True)
        row.prop(settings, "taylor_window")
        op = row.operator("rotation_points.fit_taylor", text="Whole Take")
        op.joint, op.order, op.whole_take, op.window = j.name, settings.taylor_order, True, settings.taylor_window
        op.dof, op.freedoms, op.tolerance = settings.taylor_dof, settings.taylor_freedoms, settings.taylor_tolerance
        box.prop(settings, "taylor_tolerance")
        row = box.row(align=True)
        row.operator("rotation_points.show_motion", text="Show Bake").source = 'BAKE'
        row.operator("rotation_points.show_motion", text="Show Taylor").source = 'TAYLOR'
    row = box.row(align=True)
    row.operator("rotation_points.bake", text="Bake Figure").target = 'FIGURE'
    row.operator("rotation_points.bake", text="Bake New").target = 'NEW'
    _rig(box, settings)


def _rig(layout, settings):
    """Your own armature: its bone map (each segment's bone, changeable), bake and save."""
    col = layout.box().column(align=True)
    col.label(text="Onto Your Rig", icon='ARMATURE_DATA')
    col.prop(settings, "rig")
    rig = settings.rig
    if rig is None:
        return
    col.operator("rotation_points.map_bones", text="Map Bones", icon='BONE_DATA').armature = rig.name
    if settings.rig_name == rig.name:
        for item in settings.bone_map:
            row = col.row(align=True)
            row.alert = not item.bone
            row.prop_search(item, "bone", rig.data, "bones", text=item.segment)
    row = col.row(align=True)
    op = row.operator("rotation_points.bake", text="Bake onto Rig")
    op.target, op.armature = 'ARMATURE', rig.name
    row.operator("rotation_points.save_bone_map", text="Save Bone Map").armature = rig.name


def _found(layout, scene):
    """Which markers the motion put on which segment, and what it left out (the last solve's)."""
    text = scene.get("rotation_points_found")
    if not text:
        return
    summary, *lines = text.split("\n")
    col = layout.box().column(align=True)
    col.label(text="Segments found from the motion", icon='OUTLINER_OB_ARMATURE')
    col.label(text=summary.split(";")[0].replace("segments found from the motion: ", ""))
    for line in lines:
        col.label(text=line, icon='ERROR' if "left out" in line else 'BONE_DATA')
    col.operator("rotation_points.save_correlation", text="Save Correlation (From Motion)").from_motion = True


def _export(layout):
    box = layout.box()
    box.label(text="Export", icon='EXPORT')
    row = box.row(align=True)
    row.operator("rotation_points.export_bvh", text="BVH")
    row.operator("rotation_points.export_fbx", text="FBX")
    row.operator("rotation_points.export_c3d", text="C3D")
    row = box.row(align=True)
    row.operator("rotation_points.save_motion", text="Save Motion")
    row.operator("rotation_points.load_motion", text="Get Motion")
    row.operator("rotation_points.save_data", text="Save Data")


class VIEW3D_PT_rotation_points(bpy.types.Panel):
    bl_idname = "VIEW3D_PT_rotation_points"
    bl_label = "Rotation Points"
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = "Rotation Points"

    def draw(self, context):
        layout = self.layout
        scene = context.scene
        settings = scene.rotation_points
        col = layout.column(align=True)
        col.label(text="Figure")
        row = col.row(align=True)
        row.operator("rotation_points.import_figure", text="Add Figure...", icon='ARMATURE_DATA')
        row.operator("rotation_points.export_figure", text="Export...", icon='EXPORT')
        for ob in figure_armatures(scene):
            col.label(text=f"{ob.name}: {len(ob.data.bones)} segments", icon='OUTLINER_OB_ARMATURE')
        col = layout.column(align=True)
        col.label(text="Motion Data")
        col.operator("rotation_points.import_c3d", text="Import C3D...", icon='IMPORT')
        layout.prop(settings, "show_takes")
        if settings.show_takes:
            found = takes(scene)
            if not found:
                layout.label(text="No capture imported", icon='INFO')
            for coll in found:
                box = layout.box()
                box.label(text=coll.name, icon='OUTLINER_COLLECTION')
                box.label(text=f"{coll['c3d_markers']} markers, {coll['c3d_frames']} frames "
                               f"at {coll['c3d_rate']:g} Hz ({coll['c3d_units']})")
        _files(layout, settings)
        _options(layout, settings)
        _drawing(layout, settings)
        _analysis(layout, settings, scene)
        _export(layout)


classes = (ROTATION_POINTS_UL_joints, VIEW3D_PT_rotation_points)
